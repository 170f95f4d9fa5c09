#include "losses/gaussian_window.h"

#include <algorithm>
#include <cmath>

namespace hierslam::losses_detail {

const std::array<double, 2 * kSsimRadius + 1>& ssim_window() {
  static const std::array<double, 2 * kSsimRadius + 1> window = [] {
    std::array<double, 2 * kSsimRadius + 1> g{};
    double sum = 0;
    for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
      g[k + kSsimRadius] = std::exp(-double(k * k) / (2 * kSsimSigma * kSsimSigma));
      sum += g[k + kSsimRadius];
    }
    for (double& v : g) v /= sum;
    return g;
  }();
  return window;
}

void gaussian_filter_same(const std::vector<double>& in, int width, int height,
                          std::vector<double>& out, std::vector<double>& scratch) {
  const auto& g = ssim_window();
  const size_t n = static_cast<size_t>(width) * height;
  scratch.resize(n);
  out.resize(n);

  // Pass 1, along x: scratch(x, y) = sum_i g[i] in(x + i, y), taps outside [0, width) dropped.
#pragma omp parallel for schedule(static)
  for (int y = 0; y < height; ++y) {
    const double* src = in.data() + static_cast<size_t>(y) * width;
    double* dst = scratch.data() + static_cast<size_t>(y) * width;
    // Near the left and right borders some taps fall outside and are dropped ...
    const auto border = [&](int x) {
      const int i0 = std::max(-kSsimRadius, -x), i1 = std::min(kSsimRadius, width - 1 - x);
      double s = 0;
      for (int i = i0; i <= i1; ++i) s += g[i + kSsimRadius] * src[x + i];
      dst[x] = s;
    };
    const int interior_begin = std::min(kSsimRadius, width);
    const int interior_end = std::max(interior_begin, width - kSsimRadius);
    for (int x = 0; x < interior_begin; ++x) border(x);
    // ... inside, all 11 taps are there: added tap by tap over the whole interior, the same sum
    // in the same order per pixel as a loop over the taps, but vectorized across x (per pixel,
    // the tap loop ran scalar and was the SSIM loss's largest cost).
    std::fill(dst + interior_begin, dst + interior_end, 0.0);
    for (int i = -kSsimRadius; i <= kSsimRadius; ++i) {
      const double w = g[i + kSsimRadius];
      const double* shifted = src + i;
      for (int x = interior_begin; x < interior_end; ++x) dst[x] += w * shifted[x];
    }
    for (int x = interior_end; x < width; ++x) border(x);
  }

  // Pass 2, along y: out(x, y) = sum_j g[j] scratch(x, y + j), rows outside [0, height) dropped.
#pragma omp parallel for schedule(static)
  for (int y = 0; y < height; ++y) {
    double* dst = out.data() + static_cast<size_t>(y) * width;
    std::fill(dst, dst + width, 0.0);
    const int j0 = std::max(-kSsimRadius, -y), j1 = std::min(kSsimRadius, height - 1 - y);
    for (int j = j0; j <= j1; ++j) {
      const double w = g[j + kSsimRadius];
      const double* src = scratch.data() + static_cast<size_t>(y + j) * width;
      for (int x = 0; x < width; ++x) dst[x] += w * src[x];
    }
  }
}

}  // namespace hierslam::losses_detail
