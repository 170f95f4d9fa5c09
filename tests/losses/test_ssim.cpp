// mean_ssim: against a direct (non-separable) implementation, identity, gradients against
// central differences (plain, masked, weighted), independence from the thread count.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/losses.h>
#include <omp.h>

#include "losses/finite_difference.h"
#include "losses/ssim_reference.h"

using namespace hierslam;
using hierslam::testing::max_abs;
using hierslam::testing::max_abs_difference;
using hierslam::testing::numeric_gradient;
using hierslam::testing::random_image;
using hierslam::testing::reference_ssim;

namespace {

// A "render" near the observation: y plus noise, so SSIM is well inside (0, 1).
ImageF noisy_copy(const ImageF& y, unsigned seed, float amplitude) {
  ImageF x = random_image(y.width, y.height, y.channels, seed, -amplitude, amplitude);
  for (size_t i = 0; i < x.data.size(); ++i) x.data[i] += y.data[i];
  return x;
}

}  // namespace

TEST(Ssim, MatchesDirectImplementation) {
  for (auto [w, h, c] : {std::tuple{13, 11, 3}, std::tuple{30, 17, 1}, std::tuple{4, 6, 2}}) {
    const ImageF y = random_image(w, h, c, 10);
    const ImageF x = noisy_copy(y, 11, 0.2f);
    EXPECT_NEAR(mean_ssim(x, y), reference_ssim(x, y).mean_ssim(), 1e-12)
        << w << "x" << h << "x" << c;
  }
}

TEST(Ssim, OfAnImageWithItselfIsOneWithZeroGradient) {
  const ImageF y = random_image(13, 11, 3, 12);
  ImageF grad;
  EXPECT_NEAR(mean_ssim(y, y, {}, &grad), 1.0, 1e-12);
  for (float g : grad.data) EXPECT_NEAR(g, 0.f, 1e-9);
}

TEST(Ssim, GradientMatchesFiniteDifferences) {
  const ImageF y = random_image(13, 11, 3, 13);
  const ImageF x = noisy_copy(y, 14, 0.3f);
  ImageF grad;
  mean_ssim(x, y, {}, &grad);
  const auto numeric = numeric_gradient(x, [&](const ImageF& v) { return mean_ssim(v, y); });
  EXPECT_GT(max_abs(numeric), 1e-4);  // the check is not vacuous
  EXPECT_LT(max_abs_difference(grad, numeric), 1e-5 * max_abs(numeric));
}

TEST(Ssim, MaskedAndWeightedGradientsMatchFiniteDifferences) {
  const ImageF y = random_image(13, 11, 3, 15);
  const ImageF x = noisy_copy(y, 16, 0.3f);
  ImageU8 mask(13, 11, 1, 0);
  for (int v = 2; v < 9; ++v)
    for (int u = 3; u < 12; ++u) mask.at(u, v) = 1;
  const ImageF weights = random_image(13, 11, 1, 17, 0.f, 3.f);
  for (const PixelWeights& w : {PixelWeights(mask), PixelWeights(weights)}) {
    ImageF grad;
    const double value = mean_ssim(x, y, w, &grad);
    EXPECT_GT(value, 0.0);
    EXPECT_LT(value, 1.0);
    const auto numeric =
        numeric_gradient(x, [&](const ImageF& v) { return mean_ssim(v, y, w); });
    EXPECT_LT(max_abs_difference(grad, numeric), 1e-5 * max_abs(numeric));
  }
}

TEST(Ssim, WeightedValueIsTheWeightedMeanOfTheMap) {
  const ImageF y = random_image(9, 9, 2, 18);
  const ImageF x = noisy_copy(y, 19, 0.2f);
  // Uniform weights, whatever their size, give the plain mean.
  EXPECT_NEAR(mean_ssim(x, y, ImageF(9, 9, 1, 7.f)), mean_ssim(x, y), 1e-15);
  // One pixel kept: the mean over channels of that pixel's SSIM. Its value comes from the
  // difference of the full means with and without the pixel's weight doubled.
  ImageF one(9, 9, 1, 0.f);
  one.at(4, 5) = 1.f;
  ImageF doubled(9, 9, 1, 1.f);
  doubled.at(4, 5) = 2.f;
  const double n = 81;
  // mean(doubled) = (sum S + S_p) / (n + 1) and mean(plain) = sum S / n, so
  // S_p = (n + 1) mean(doubled) - n mean(plain).
  EXPECT_NEAR(mean_ssim(x, y, one), (n + 1) * mean_ssim(x, y, doubled) - n * mean_ssim(x, y),
              1e-12);
}

TEST(Ssim, SameResultForAnyThreadCount) {
  const ImageF y = random_image(64, 41, 3, 20);
  const ImageF x = noisy_copy(y, 21, 0.2f);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  ImageF grad1, grad4;
  const double v1 = mean_ssim(x, y, {}, &grad1);
  omp_set_num_threads(4);
  const double v4 = mean_ssim(x, y, {}, &grad4);
  omp_set_num_threads(threads);
  EXPECT_EQ(v1, v4);
  EXPECT_EQ(grad1.data, grad4.data);
}

TEST(Ssim, GradientOnALargerImageAtSampledPixels) {
  // Borders, corners and the interior of an image wider than the window.
  const ImageF y = random_image(40, 29, 3, 22);
  const ImageF x = noisy_copy(y, 23, 0.25f);
  ImageF grad;
  mean_ssim(x, y, {}, &grad);
  for (auto [u, v, c] : {std::tuple{0, 0, 0}, std::tuple{39, 28, 2}, std::tuple{20, 14, 1},
                         std::tuple{5, 0, 2}, std::tuple{39, 10, 0}}) {
    ImageF xp = x, xm = x;
    xp.at(u, v, c) += 1e-3f;
    xm.at(u, v, c) -= 1e-3f;
    const double numeric = (mean_ssim(xp, y) - mean_ssim(xm, y)) /
                           (double(xp.at(u, v, c)) - double(xm.at(u, v, c)));
    EXPECT_NEAR(grad.at(u, v, c), numeric, 1e-5 * std::abs(numeric) + 1e-10)
        << u << "," << v << "," << c;
  }
}

TEST(Ssim, RejectsBadShapes) {
  EXPECT_THROW(mean_ssim(ImageF(4, 4, 3), ImageF(4, 4, 1)), Error);
  EXPECT_THROW(mean_ssim(ImageF(), ImageF()), Error);
}
