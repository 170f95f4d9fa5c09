#include "losses/gaussian_window.h"

#include <hierslam/error.h>

#include "core/simd_variants.h"

#include <algorithm>
#include <cmath>
#include <cstring>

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

namespace {

/// dst[x] = sum_t w[t] rows[t][x] for x in [0, n), t = 0..taps-1 in order: the same sum in the
/// same order per pixel as a loop over the taps (bit for bit). Blocks of output pixels stay in
/// registers across all taps (one load per tap, one store per block, instead of a load, add
/// and store of the output per tap), four registers at a time so that four add chains run
/// side by side; then one register, then pixel by pixel. kLanes: doubles per register.
template <int kLanes>
__attribute__((always_inline)) inline void weighted_sum_lanes(const double* const* rows, const double* w,
                                                              int taps, int n, double* dst) {
  typedef double reg __attribute__((vector_size(8 * kLanes)));
  constexpr int kWide = 4 * kLanes;
  int x = 0;
  for (; x + kWide <= n; x += kWide) {
    reg acc[4] = {};
    for (int t = 0; t < taps; ++t)
      for (int k = 0; k < 4; ++k) {
        reg r;
        std::memcpy(&r, rows[t] + x + k * kLanes, sizeof r);
        acc[k] += w[t] * r;
      }
    for (int k = 0; k < 4; ++k) std::memcpy(dst + x + k * kLanes, &acc[k], sizeof acc[k]);
  }
  for (; x + kLanes <= n; x += kLanes) {
    reg acc = {};
    for (int t = 0; t < taps; ++t) {
      reg r;
      std::memcpy(&r, rows[t] + x, sizeof r);
      acc += w[t] * r;
    }
    std::memcpy(dst + x, &acc, sizeof acc);
  }
  for (; x < n; ++x) {
    double s = 0;
    for (int t = 0; t < taps; ++t) s += w[t] * rows[t][x];
    dst[x] = s;
  }
}

// One build per instruction set. Without fused multiply-adds (-ffp-contract=off for this file)
// every variant gives the same bits.
using WeightedSum = void (*)(const double* const*, const double*, int, int, double*);
#if defined(__x86_64__) || defined(__i386__)
#define HS_X86 1
__attribute__((target("avx512f"))) void weighted_sum_avx512(const double* const* rows, const double* w,
                                                            int taps, int n, double* dst) {
  weighted_sum_lanes<8>(rows, w, taps, n, dst);
}
__attribute__((target("avx2"))) void weighted_sum_avx2(const double* const* rows, const double* w, int taps,
                                                       int n, double* dst) {
  weighted_sum_lanes<4>(rows, w, taps, n, dst);
}
#endif
/// Baseline x86-64 (the name the blends give it; the portable build elsewhere).
void weighted_sum_sse2(const double* const* rows, const double* w, int taps, int n, double* dst) {
  weighted_sum_lanes<2>(rows, w, taps, n, dst);
}

struct Variant {
  const char* name;  // as core/simd_variants.h names it
  WeightedSum run;
};
constexpr Variant kVariants[] = {
#if HS_X86
    {"avx512", weighted_sum_avx512},
    {"avx2", weighted_sum_avx2},
#endif
    {"sse2", weighted_sum_sse2}};
WeightedSum pick(const std::string& name) {
  for (const Variant& v : kVariants)
    if (name == v.name && simd::supported(name)) return v.run;
  throw Error("SIMD variant '" + name + "' of the SSIM filter is not available on this processor");
}

}  // namespace

std::vector<std::string> gaussian_filter_variants() {
  std::vector<std::string> names;
  for (const Variant& v : kVariants)
    if (simd::supported(v.name)) names.push_back(v.name);
  return names;
}

void gaussian_filter_same(const std::vector<double>& in, int width, int height,
                          std::vector<double>& out, std::vector<double>& scratch,
                          const std::string& variant) {
  // The default is looked up once: gaussian_filter_same runs 24 times a mapping iteration.
  static const WeightedSum default_sum = pick(simd::default_variant());
  const WeightedSum weighted_sum = variant.empty() ? default_sum : pick(variant);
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
    // ... inside, all 11 taps are there: the 11 shifted copies of the row, weighted and summed
    // across x (per pixel, the tap loop ran scalar and was the SSIM loss's largest cost).
    const double* shifted[2 * kSsimRadius + 1];
    for (int i = -kSsimRadius; i <= kSsimRadius; ++i) shifted[i + kSsimRadius] = src + interior_begin + i;
    weighted_sum(shifted, g.data(), 2 * kSsimRadius + 1, interior_end - interior_begin, dst + interior_begin);
    for (int x = interior_end; x < width; ++x) border(x);
  }

  // Pass 2, along y: out(x, y) = sum_j g[j] scratch(x, y + j), rows outside [0, height) dropped.
#pragma omp parallel for schedule(static)
  for (int y = 0; y < height; ++y) {
    const int j0 = std::max(-kSsimRadius, -y), j1 = std::min(kSsimRadius, height - 1 - y);
    const double* rows[2 * kSsimRadius + 1];
    for (int j = j0; j <= j1; ++j) rows[j - j0] = scratch.data() + static_cast<size_t>(y + j) * width;
    weighted_sum(rows, g.data() + (j0 + kSsimRadius), j1 - j0 + 1, width,
                 out.data() + static_cast<size_t>(y) * width);
  }
}

}  // namespace hierslam::losses_detail
