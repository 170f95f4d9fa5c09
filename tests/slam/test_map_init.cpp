// Seeding Gaussians from an RGB-D frame.
#include <gtest/gtest.h>

#include <hierslam/error.h>
#include <hierslam/map_init.h>

using namespace hierslam;

TEST(MapInit, OneGaussianPerValidMaskedPixel) {
  const Intrinsics K{50, 40, 3.5, 2.5, 8, 6};
  ImageF color(8, 6, 3, 0.25f), depth(8, 6, 1, 2.0f);
  depth.at(1, 1) = 0.f;                                    // invalid depth: no Gaussian
  depth.at(2, 1) = std::numeric_limits<float>::quiet_NaN();  // nor here
  ImageU8 mask(8, 6, 1, 1);
  mask.at(3, 3) = 0;
  const Mat4 c2w = se3_exp((Vec6() << 0.1, -0.2, 0.3, 0.05, 0.02, -0.1).finished());
  GaussianMap map(3);
  EXPECT_EQ(add_gaussians_from_depth(map, color, depth, K, c2w, &mask, 7), 48u - 3u);
  // The first Gaussian is pixel (0, 0) back-projected at 2 m and moved to the world.
  const Eigen::Vector3d pc((0 - 3.5) / 50 * 2, (0 - 2.5) / 40 * 2, 2);
  const Eigen::Vector3d pw = (c2w * pc.homogeneous()).head<3>();
  EXPECT_NEAR(map.means()[0], pw.x(), 1e-5);
  EXPECT_NEAR(map.means()[1], pw.y(), 1e-5);
  EXPECT_NEAR(map.means()[2], pw.z(), 1e-5);
  EXPECT_NEAR(std::exp(map.log_radii()[0]), 2.0 / 45.0, 1e-6);  // depth / mean focal
  EXPECT_EQ(map.opacity_logits()[0], 0.f);
  EXPECT_EQ(map.colors()[0], 0.25f);
  for (size_t i = 0; i < map.size() * 3; ++i) {
    EXPECT_GE(map.semantics()[i], 0.f);
    EXPECT_LT(map.semantics()[i], 1.f);
  }
  // Same seed, same embeddings; another seed, others.
  GaussianMap again(3), other(3);
  add_gaussians_from_depth(again, color, depth, K, c2w, &mask, 7);
  add_gaussians_from_depth(other, color, depth, K, c2w, &mask, 8);
  EXPECT_TRUE(std::equal(map.semantics(), map.semantics() + 3 * map.size(), again.semantics()));
  EXPECT_FALSE(std::equal(map.semantics(), map.semantics() + 3 * map.size(), other.semantics()));
}

TEST(MapInit, RejectsMismatchedImages) {
  const Intrinsics K{50, 40, 3.5, 2.5, 8, 6};
  GaussianMap map(0);
  EXPECT_THROW(add_gaussians_from_depth(map, ImageF(8, 6, 3), ImageF(7, 6, 1), K, Mat4::Identity()), Error);
  EXPECT_THROW(add_gaussians_from_depth(map, ImageF(8, 6, 3), ImageF(8, 6, 1), K.scaled(0.5), Mat4::Identity()), Error);
}
