#pragma once
// One Gaussian's footprint at one pixel: the rule shared by the forward and backward blends,
// so that both make exactly the same threshold decisions.
#include <cmath>

#include "raster/raster_constants.h"

namespace hierslam::cpu {

template <typename S>
struct Splat {
  S u, v;     // 2D mean
  S A, B, C;  // conic
  S opacity;
};

/// The footprint of `s` at pixel centre (px, py). Returns false when the pixel lies outside the
/// 3-sigma ellipse or alpha < 1/255. Otherwise sets dx, dy (mean - pixel), G = exp(-power) and
/// alpha = min(0.99, opacity * G); `clamped` tells whether the 0.99 clamp was hit.
template <typename S>
inline bool splat_at(const Splat<S>& s, S px, S py, S& dx, S& dy, S& G, S& alpha, bool& clamped) {
  dx = s.u - px;
  dy = s.v - py;
  const S power = S(0.5) * (s.A * dx * dx + s.C * dy * dy) + s.B * dx * dy;
  if (power > S(HS_MAX_POWER) || power < S(0)) return false;
  G = std::exp(-power);
  const S a = s.opacity * G;
  if (a < S(HS_ALPHA_MIN)) return false;
  clamped = a > S(HS_ALPHA_MAX);
  alpha = clamped ? S(HS_ALPHA_MAX) : a;
  return true;
}

}  // namespace hierslam::cpu
