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

// mapping.semantic_init "labels": a Gaussian starts at its pixel's class code (one slot per
// level), as its colour starts at the pixel's; pixels of classes the tree does not know stay
// random, drawn as without labels.
TEST(MapInit, SeedsEmbeddingsFromTheLabelsCodes) {
  // levels [2, 3] (D = 5): "p" has children p0, p1, p2; "q" has one child q0.
  const ClassTree tree = ClassTree::build({{10, "p", 0, -1, 0}, {11, "q", 0, -1, 1}, {20, "p0", 1, 10, 0},
                                           {21, "p1", 1, 10, 1}, {22, "p2", 1, 10, 2}, {23, "q0", 1, 11, 0}},
                                          {{0, "void", 23}, {1, "a", 20}, {2, "b", 21}, {3, "c", 22}});
  const Intrinsics K{50, 40, 1.5, 0.5, 4, 2};
  ImageF color(4, 2, 3, 0.5f), depth(4, 2, 1, 1.5f);
  ImageI32 labels(4, 2, 1, 0);
  labels.at(0, 0) = 2;   // b: p (slot 0), p1 (slot 1 of level 1)
  labels.at(1, 0) = 3;   // c: p, p2
  labels.at(2, 0) = 0;   // void: q, q0
  labels.at(3, 0) = 77;  // not in the tree: random
  depth.at(0, 1) = 0.f;  // no Gaussian
  GaussianMap seeded(tree.dims()), random(tree.dims());
  ASSERT_EQ(add_gaussians_from_depth(seeded, color, depth, K, Mat4::Identity(), nullptr, 5, &labels, &tree), 7u);
  ASSERT_EQ(add_gaussians_from_depth(random, color, depth, K, Mat4::Identity(), nullptr, 5), 7u);
  const auto h = [&](const GaussianMap& m, size_t i) {
    return std::vector<float>(m.semantics() + i * 5, m.semantics() + (i + 1) * 5);
  };
  EXPECT_EQ(h(seeded, 0), (std::vector<float>{1, 0, 0, 1, 0}));
  EXPECT_EQ(h(seeded, 1), (std::vector<float>{1, 0, 0, 0, 1}));
  EXPECT_EQ(h(seeded, 2), (std::vector<float>{0, 1, 1, 0, 0}));
  EXPECT_EQ(h(seeded, 3), h(random, 3));  // class 77: as without labels
  EXPECT_EQ(h(seeded, 4), tree.encode(0));  // pixel (1, 1): void again, after the skipped (0, 1)
  for (size_t i = 0; i < 7; ++i) EXPECT_EQ(seeded.colors()[3 * i], 0.5f);

  // Both or neither; sizes and widths that do not fit are refused.
  GaussianMap map(tree.dims());
  EXPECT_THROW(add_gaussians_from_depth(map, color, depth, K, Mat4::Identity(), nullptr, 0, &labels, nullptr), Error);
  EXPECT_THROW(add_gaussians_from_depth(map, color, depth, K, Mat4::Identity(), nullptr, 0, nullptr, &tree), Error);
  const ImageI32 small(3, 2, 1, 0);
  EXPECT_THROW(add_gaussians_from_depth(map, color, depth, K, Mat4::Identity(), nullptr, 0, &small, &tree), Error);
  GaussianMap narrow(3);
  EXPECT_THROW(add_gaussians_from_depth(narrow, color, depth, K, Mat4::Identity(), nullptr, 0, &labels, &tree), Error);
  EXPECT_EQ(map.size(), 0u);
}
