// The mapping colour loss and the depth L1 wrappers.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/losses.h>

#include <cmath>
#include <limits>

#include "losses/finite_difference.h"
#include "losses/ssim_reference.h"

using namespace hierslam;
using hierslam::testing::max_abs;
using hierslam::testing::max_abs_difference;
using hierslam::testing::numeric_gradient;
using hierslam::testing::random_image;

TEST(MappingColorLoss, IsTheWeightedSumOfL1AndSsim) {
  const ImageF observed = random_image(13, 11, 3, 30);
  // rendered = observed +- (0.02 .. 0.22): |r - o| >= 0.02, so no difference step crosses a kink.
  const ImageF offsets = random_image(13, 11, 3, 31, 0.02f, 0.22f);
  ImageF rendered = observed;
  for (size_t i = 0; i < rendered.data.size(); ++i)
    rendered.data[i] += i % 2 ? offsets.data[i] : -offsets.data[i];
  const double expected = 0.8 * l1_loss(rendered, observed, Reduction::kMean) +
                          0.2 * (1 - mean_ssim(rendered, observed));
  ImageF grad;
  EXPECT_NEAR(mapping_color_loss(rendered, observed, {}, &grad), expected, 1e-15);
  const auto numeric = numeric_gradient(
      rendered, [&](const ImageF& r) { return mapping_color_loss(r, observed); });
  EXPECT_LT(max_abs_difference(grad, numeric), 1e-5 * max_abs(numeric));
}

TEST(DepthL1Loss, CountsOnlyValidObservedDepth) {
  ImageF rendered(4, 1, 1), observed(4, 1, 1);
  rendered.data = {1.0f, 2.0f, 3.0f, 4.0f};
  observed.data = {1.5f, 0.0f, std::numeric_limits<float>::quiet_NaN(), 3.0f};
  ImageF grad;
  // Valid: pixels 0 and 3, |diffs| 0.5 and 1.
  EXPECT_DOUBLE_EQ(depth_l1_loss(rendered, observed, Reduction::kSum, {}, &grad), 1.5);
  EXPECT_EQ(grad.data, (std::vector<float>{-1.f, 0.f, 0.f, 1.f}));
  EXPECT_DOUBLE_EQ(depth_l1_loss(rendered, observed, Reduction::kMean, {}, &grad), 0.75);
  EXPECT_EQ(grad.data, (std::vector<float>{-0.5f, 0.f, 0.f, 0.5f}));
  // With a silhouette mask that drops pixel 3 as well.
  ImageU8 silhouette(4, 1, 1, 1);
  silhouette.data[3] = 0;
  EXPECT_DOUBLE_EQ(depth_l1_loss(rendered, observed, Reduction::kSum, silhouette), 0.5);
}

TEST(DepthL1Loss, RejectsColourImages) {
  EXPECT_THROW(depth_l1_loss(ImageF(4, 4, 3), ImageF(4, 4, 3), Reduction::kSum), Error);
}
