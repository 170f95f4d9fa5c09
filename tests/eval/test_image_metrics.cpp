// PSNR, SSIM, MS-SSIM, depth L1 and the invalid-depth zeroing.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/evaluation.h>

#include <cmath>
#include <limits>

#include "losses/ssim_reference.h"

using namespace hierslam;
using hierslam::testing::random_image;
using hierslam::testing::reference_ssim;

namespace {

// The smooth test pattern whose MS-SSIM was computed outside this project (see below).
// Each value is evaluated in double in this order and rounded to float.
void msssim_pattern(ImageF& x, ImageF& y, int W, int H) {
  x = ImageF(W, H, 3);
  y = ImageF(W, H, 3);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      for (int c = 0; c < 3; ++c) {
        const double base = 0.5 + 0.4 * std::sin(0.05 * (c + 1) * u + 0.07 * v);
        x.at(u, v, c) = static_cast<float>(base);
        y.at(u, v, c) = static_cast<float>(base + 0.1 * std::cos(0.13 * u - 0.11 * v + c));
      }
}

ImageF noisy_copy(const ImageF& y, unsigned seed, float amplitude) {
  ImageF x = random_image(y.width, y.height, y.channels, seed, -amplitude, amplitude);
  for (size_t i = 0; i < x.data.size(); ++i) x.data[i] += y.data[i];
  return x;
}

}  // namespace

TEST(Psnr, ByHandAndInfinityForIdenticalImages) {
  const ImageF a = random_image(8, 6, 3, 1);
  EXPECT_EQ(psnr(a, a), std::numeric_limits<double>::infinity());
  ImageF b = a;
  for (float& v : b.data) v += 0.1f;  // MSE = 0.01 -> 20 dB
  EXPECT_NEAR(psnr(a, b), 20.0, 1e-5);
  EXPECT_THROW(psnr(a, ImageF(8, 6, 1)), Error);
}

TEST(ZeroInvalidDepth, ZeroesEveryChannelWhereDepthIsInvalid) {
  ImageF image(3, 1, 3, 0.5f), depth(3, 1, 1);
  depth.data = {1.0f, 0.0f, std::numeric_limits<float>::quiet_NaN()};
  zero_invalid_depth(image, depth);
  EXPECT_EQ(image.data, (std::vector<float>{0.5f, 0.5f, 0.5f, 0, 0, 0, 0, 0, 0}));
  EXPECT_THROW(zero_invalid_depth(image, ImageF(3, 2, 1)), Error);
}

TEST(DepthL1, OverPixelsWhereBothDepthsAreValid) {
  ImageF rendered(5, 1, 1), observed(5, 1, 1);
  rendered.data = {1.0f, 2.0f, 0.0f, 4.0f, 1.0f};
  observed.data = {1.5f, 0.0f, 3.0f, 3.0f, std::numeric_limits<float>::infinity()};
  EXPECT_NEAR(depth_l1(rendered, observed), (0.5 + 1.0) / 2, 1e-12);  // pixels 0 and 3
  EXPECT_THROW(depth_l1(ImageF(2, 1, 1, 0.f), ImageF(2, 1, 1, 1.f)), Error);
}

TEST(EvalSsim, MatchesTheDirectSameWindowImplementation) {
  const ImageF y = random_image(23, 17, 3, 2);
  const ImageF x = noisy_copy(y, 3, 0.2f);
  EXPECT_NEAR(ssim(x, y), reference_ssim(x, y).mean_ssim(), 1e-12);
  EXPECT_NEAR(ssim(y, y), 1.0, 1e-12);
}

TEST(MsSsim, OfIdenticalImagesIsOne) {
  const ImageF y = random_image(170, 165, 3, 4);
  EXPECT_NEAR(ms_ssim(y, y), 1.0, 1e-12);
  const ImageF small = random_image(30, 25, 1, 5);  // fewer scales
  EXPECT_NEAR(ms_ssim(small, small), 1.0, 1e-12);
}

TEST(MsSsim, MatchesAPortOfPytorchMsssim) {
  // 0.939986055515: pytorch_msssim 1.0.0's ms_ssim(X, Y, data_range=1) ported line by line to
  // numpy in float64 (valid Gaussian filtering, avg_pool2d with padding side % 2, relu, the 5
  // weights), run on this pattern (170 x 165: odd sides exercise the pooling's padding). Torch
  // itself could not be installed here; the port was read against the package's source.
  ImageF x, y;
  msssim_pattern(x, y, 170, 165);
  EXPECT_NEAR(ms_ssim(x, y), 0.939986055515, 1e-9);
}

TEST(MsSsim, SmallImagesUseFewerScales) {
  // A smaller side of 11..20 leaves one scale: the valid-window SSIM clamped at 0.
  const ImageF y = random_image(19, 15, 2, 6);
  const ImageF x = noisy_copy(y, 7, 0.2f);
  const auto ref = reference_ssim(x, y, /*valid=*/true);
  const double expected = (std::max(0.0, ref.ssim[0]) + std::max(0.0, ref.ssim[1])) / 2;
  EXPECT_NEAR(ms_ssim(x, y), expected, 1e-12);
  // A smaller side of 21..40 gives two scales: cs at full size ^ (0.0448 / 0.3304) times the
  // SSIM of the pooled image ^ (0.2856 / 0.3304); its value lies between the two terms.
  const ImageF y2 = random_image(30, 21, 1, 8);
  const ImageF x2 = noisy_copy(y2, 9, 0.2f);
  const double v = ms_ssim(x2, y2);
  EXPECT_GT(v, 0.0);
  EXPECT_LT(v, 1.0);
  EXPECT_THROW(ms_ssim(ImageF(10, 40, 3), ImageF(10, 40, 3)), Error);
}

TEST(MsSsim, MoreDifferentImagesScoreLower) {
  const ImageF y = random_image(170, 170, 3, 10);
  const double close = ms_ssim(noisy_copy(y, 11, 0.05f), y);
  const double far = ms_ssim(noisy_copy(y, 11, 0.3f), y);
  EXPECT_GT(close, far);
  EXPECT_LT(close, 1.0);
}
