// One Gaussian's footprint at one pixel, shared by the forward and backward blends (the
// GLSL twin of src/raster/cpu/splat.h, with the arithmetic of the CPU float path in
// blend_rows.h), so that every blend makes the same threshold decisions.
#ifndef HS_SPLAT_GLSL
#define HS_SPLAT_GLSL
#include "raster_constants.h"

// exp(-p) for p in [0, 4.5], as blend_rows.h's exp_neg: 2^(-p log2 e), the integer part into
// the exponent bits, the rest f in [-1/2, 1/2] through the degree-6 Taylor polynomial of 2^f
// (|relative error| < 4e-7). Same operations as the CPU, so the same alpha up to rounding of
// fused multiply-adds (`precise` forbids the shader compiler to fuse).
float hs_exp_neg(float p) {
  precise float t = p * -1.44269504;
  const int n = int(t - 0.5);  // truncation: round to nearest for t <= 0
  precise float f = t - float(n);
  precise float q = 1.5403530e-4;
  q = q * f + 1.3333558e-3;
  q = q * f + 9.6181291e-3;
  q = q * f + 5.5504109e-2;
  q = q * f + 2.4022651e-1;
  q = q * f + 6.9314718e-1;
  q = q * f + 1.0;
  return q * intBitsToFloat((n + 127) << 23);
}

struct Footprint {
  float dx, dy;  // mean - pixel centre
  float G;       // exp(-power)
  float alpha;   // min(0.99, opacity G)
  bool clamped;  // the 0.99 clamp was hit (no gradient through alpha)
};

// The footprint of the Gaussian (u, v, conic A B C, opacity o) at pixel centre (px, py):
// false outside the 3-sigma ellipse (power = A dx^2 / 2 + B dx dy + C dy^2 / 2 > 4.5) or
// when alpha < 1/255. The power is summed in the CPU's order: (A/2) dx^2 + (B dx dy + (C/2) dy^2).
bool splat_at(float u, float v, float A, float B, float C, float o, float px, float py,
              out Footprint f) {
  f.dx = u - px;
  f.dy = v - py;
  precise float ax = (0.5 * A) * f.dx * f.dx;
  precise float bx = B * f.dx;
  precise float power = ax + (bx * f.dy + (0.5 * C) * (f.dy * f.dy));
  f.G = 0.0;
  f.alpha = 0.0;
  f.clamped = false;
  if (!(power <= float(HS_MAX_POWER) && power >= 0.0)) return false;
  f.G = hs_exp_neg(power);
  precise float a = o * f.G;
  if (!(a >= float(HS_ALPHA_MIN))) return false;
  f.clamped = a > float(HS_ALPHA_MAX);
  f.alpha = f.clamped ? float(HS_ALPHA_MAX) : a;
  return true;
}

#endif
