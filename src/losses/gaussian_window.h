#pragma once
// The SSIM window of the loss: a normalised 11-tap Gaussian (sigma 1.5), applied separably as a
// "same"-size filter with zero padding, on one channel plane of doubles (row-major, W x H).
#include <array>
#include <string>
#include <vector>

namespace hierslam::losses_detail {

constexpr int kSsimRadius = 5;  // 11 taps
constexpr double kSsimSigma = 1.5;

/// The 11 normalised weights g[k + 5] = exp(-k^2 / (2 sigma^2)) / sum, k = -5..5.
const std::array<double, 2 * kSsimRadius + 1>& ssim_window();

/// out(x, y) = sum_{i,j} g[i] g[j] in(x + i, y + j), with `in` taken as 0 outside the image.
/// The 2-D window is symmetric and the padding is zero, so this filter is its own adjoint:
/// the same call maps a gradient wrt `out` to the gradient wrt `in`.
/// `scratch` is resized as needed; `out` must not alias `in`. OpenMP over rows.
/// `variant`: the instruction set of the weighted sums ("avx512", "avx2", "sse2"; every one
/// gives the same bits); "" picks the one HIERSLAM_SIMD names, else the best available.
void gaussian_filter_same(const std::vector<double>& in, int width, int height,
                          std::vector<double>& out, std::vector<double>& scratch,
                          const std::string& variant = "");

/// The variants of gaussian_filter_same this processor runs, best first.
std::vector<std::string> gaussian_filter_variants();

}  // namespace hierslam::losses_detail
