// L1 loss: values by hand, gradients against central differences, masks and weights.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/losses.h>

#include "losses/finite_difference.h"
#include "losses/ssim_reference.h"

using namespace hierslam;
using hierslam::testing::max_abs;
using hierslam::testing::max_abs_difference;
using hierslam::testing::numeric_gradient;
using hierslam::testing::random_image;

namespace {

// b = a + a random offset of at least 0.01 in magnitude, so no finite-difference step of
// 1e-3 crosses the kink of |a - b|.
ImageF offset_image(const ImageF& a, unsigned seed) {
  ImageF b = random_image(a.width, a.height, a.channels, seed, 0.01f, 0.3f);
  for (size_t i = 0; i < b.data.size(); ++i) b.data[i] = a.data[i] + (i % 3 == 1 ? -b.data[i] : b.data[i]);
  return b;
}

ImageU8 random_mask(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  ImageU8 m(w, h, 1);
  for (auto& v : m.data) v = rng() % 3 ? 255 : 0;  // about two thirds kept
  return m;
}

}  // namespace

TEST(L1Loss, ValueByHand) {
  ImageF a(2, 1, 2), b(2, 1, 2);
  a.data = {0.5f, 0.25f, 1.0f, 0.0f};
  b.data = {0.0f, 0.25f, 0.5f, 1.0f};
  // |diffs| = 0.5, 0, 0.5, 1
  EXPECT_DOUBLE_EQ(l1_loss(a, b, Reduction::kSum), 2.0);
  EXPECT_DOUBLE_EQ(l1_loss(a, b, Reduction::kMean), 0.5);
  ImageU8 mask(2, 1, 1);
  mask.data = {0, 1};  // second pixel only: 0.5 + 1
  EXPECT_DOUBLE_EQ(l1_loss(a, b, Reduction::kSum, mask), 1.5);
  EXPECT_DOUBLE_EQ(l1_loss(a, b, Reduction::kMean, mask), 0.75);
  ImageF weights(2, 1, 1);
  weights.data = {2.0f, 0.5f};  // (2 * 0.5 + 0.5 * 1.5) and / (2 * 2.5)
  EXPECT_DOUBLE_EQ(l1_loss(a, b, Reduction::kSum, weights), 1.75);
  EXPECT_DOUBLE_EQ(l1_loss(a, b, Reduction::kMean, weights), 1.75 / 5.0);
}

TEST(L1Loss, GradientIsSignAndZeroAtEquality) {
  ImageF a(3, 1, 1), b(3, 1, 1), grad;
  a.data = {0.2f, 0.5f, 0.9f};
  b.data = {0.4f, 0.5f, 0.1f};
  l1_loss(a, b, Reduction::kSum, {}, &grad);
  EXPECT_EQ(grad.data, (std::vector<float>{-1.f, 0.f, 1.f}));
  l1_loss(a, b, Reduction::kMean, {}, &grad);
  EXPECT_FLOAT_EQ(grad.data[0], -1.f / 3);
  EXPECT_EQ(grad.data[1], 0.f);
}

TEST(L1Loss, GradientMatchesFiniteDifferences) {
  const ImageF a = random_image(13, 11, 3, 1);
  const ImageF b = offset_image(a, 2);
  const ImageU8 mask = random_mask(13, 11, 3);
  const ImageF weights = random_image(13, 11, 1, 4, 0.f, 2.f);
  for (Reduction r : {Reduction::kSum, Reduction::kMean}) {
    for (int kind = 0; kind < 3; ++kind) {
      const PixelWeights w = kind == 0 ? PixelWeights() : kind == 1 ? PixelWeights(mask)
                                                                    : PixelWeights(weights);
      ImageF grad;
      l1_loss(a, b, r, w, &grad);
      const auto numeric =
          numeric_gradient(a, [&](const ImageF& x) { return l1_loss(x, b, r, w); });
      EXPECT_LT(max_abs_difference(grad, numeric), 1e-9 + 1e-6 * max_abs(numeric))
          << "reduction " << int(r) << ", weights kind " << kind;
    }
  }
  // Masked-out pixels get exactly zero gradient.
  ImageF grad;
  l1_loss(a, b, Reduction::kMean, mask, &grad);
  for (size_t p = 0; p < mask.data.size(); ++p)
    if (!mask.data[p])
      for (int c = 0; c < 3; ++c) EXPECT_EQ(grad.data[p * 3 + c], 0.f);
}

TEST(L1Loss, EmptyMaskMeansZero) {
  const ImageF a = random_image(4, 3, 3, 5), b = random_image(4, 3, 3, 6);
  const ImageU8 none(4, 3, 1, 0);
  ImageF grad;
  EXPECT_EQ(l1_loss(a, b, Reduction::kMean, none, &grad), 0.0);
  for (float g : grad.data) EXPECT_EQ(g, 0.f);
}

TEST(L1Loss, RejectsBadShapes) {
  const ImageF a(4, 3, 3), b(4, 3, 1), c(4, 3, 3);
  EXPECT_THROW(l1_loss(a, b, Reduction::kSum), Error);
  const ImageU8 wrong_mask(3, 4, 1);
  EXPECT_THROW(l1_loss(a, c, Reduction::kSum, wrong_mask), Error);
  ImageF negative(4, 3, 1, 1.f);
  negative.data[5] = -1.f;
  EXPECT_THROW(l1_loss(a, c, Reduction::kSum, negative), Error);
}
