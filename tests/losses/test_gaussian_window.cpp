// The SSIM window's separable filter: every compiled instruction-set variant against a plain
// loop over the taps, bit for bit (the variants add the same products in the same order).
#include <gtest/gtest.h>
#include <hierslam/error.h>

#include <random>
#include <string>
#include <vector>

#include "losses/gaussian_window.h"

using hierslam::losses_detail::gaussian_filter_same;
using hierslam::losses_detail::gaussian_filter_variants;
using hierslam::losses_detail::kSsimRadius;
using hierslam::losses_detail::ssim_window;

namespace {

/// out(x, y) = sum_j g[j] (sum_i g[i] in(x + i, y + j)), taps outside the image dropped, each
/// sum from 0 in increasing tap order: the order gaussian_filter_same documents.
std::vector<double> plain_filter(const std::vector<double>& in, int W, int H) {
  const auto& g = ssim_window();
  std::vector<double> rows(in.size()), out(in.size());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      double s = 0;
      for (int i = -kSsimRadius; i <= kSsimRadius; ++i)
        if (x + i >= 0 && x + i < W) s += g[i + kSsimRadius] * in[size_t(y) * W + x + i];
      rows[size_t(y) * W + x] = s;
    }
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      double s = 0;
      for (int j = -kSsimRadius; j <= kSsimRadius; ++j)
        if (y + j >= 0 && y + j < H) s += g[j + kSsimRadius] * rows[size_t(y + j) * W + x];
      out[size_t(y) * W + x] = s;
    }
  return out;
}

}  // namespace

TEST(GaussianWindow, EveryVariantMatchesThePlainLoopBitForBit) {
  // Widths that exercise the 4-register blocks, the one-register blocks and the single pixels
  // of every variant (AVX-512: 32 and 8 doubles), and images narrower than the window.
  for (auto [W, H] : {std::pair{83, 41}, std::pair{64, 3}, std::pair{7, 12}, std::pair{1, 1}}) {
    std::mt19937 rng(W * 131 + H);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<double> in(size_t(W) * H);
    for (double& v : in) v = u(rng);
    const std::vector<double> expected = plain_filter(in, W, H);
    const std::vector<std::string> variants = gaussian_filter_variants();
    ASSERT_FALSE(variants.empty());
    for (const std::string& variant : variants) {
      std::vector<double> out, scratch;
      gaussian_filter_same(in, W, H, out, scratch, variant);
      ASSERT_EQ(out.size(), expected.size());
      size_t differing = 0;
      for (size_t p = 0; p < out.size(); ++p) differing += out[p] != expected[p];
      EXPECT_EQ(differing, 0u) << variant << " at " << W << "x" << H;
    }
  }
}

TEST(GaussianWindow, AnUnknownVariantIsAnError) {
  std::vector<double> in(16, 1.0), out, scratch;
  try {
    gaussian_filter_same(in, 4, 4, out, scratch, "avx9000");
    FAIL() << "no error for an unknown variant";
  } catch (const hierslam::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'avx9000'"), std::string::npos) << e.what();
  }
}
