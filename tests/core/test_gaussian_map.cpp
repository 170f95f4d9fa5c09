#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/gaussian_map.h>

using namespace hierslam;

static void add_numbered(GaussianMap& m, int i) {
  const float mean[3] = {float(i), float(i) + 0.5f, 1.f};
  const float color[3] = {0.1f * i, 0.2f, 0.3f};
  std::vector<float> sem(m.semantic_dims(), float(i));
  m.add(mean, -float(i), color, 0.5f * i, sem.empty() ? nullptr : sem.data());
}

TEST(GaussianMap, AddRemoveCompactsInOrder) {
  GaussianMap m(4);
  for (int i = 0; i < 10; ++i) add_numbered(m, i);
  ASSERT_EQ(m.size(), 10u);
  std::vector<unsigned char> rm(10, 0);
  rm[0] = rm[3] = rm[9] = 1;
  EXPECT_EQ(m.remove_if(rm), 3u);
  ASSERT_EQ(m.size(), 7u);
  const int expect[] = {1, 2, 4, 5, 6, 7, 8};
  for (int k = 0; k < 7; ++k) {
    const int i = expect[k];
    EXPECT_EQ(m.means()[3 * k], float(i));
    EXPECT_EQ(m.log_radii()[k], -float(i));
    EXPECT_EQ(m.opacity_logits()[k], 0.5f * i);
    for (int d = 0; d < 4; ++d) EXPECT_EQ(m.semantics()[4 * k + d], float(i));
  }
  EXPECT_EQ(m.parameter_bytes(), 7u * (8 + 4) * sizeof(float));
  EXPECT_EQ(m.semantic_bytes(), 7u * 4 * sizeof(float));
}

TEST(GaussianMap, NoReallocationWithinCapacity) {
  GaussianMap m(0);
  m.reserve(1000);
  const float* before = m.log_radii();
  for (int i = 0; i < 1000; ++i) add_numbered(m, i);
  EXPECT_EQ(m.log_radii(), before);
  std::vector<unsigned char> rm(m.size(), 1);
  m.remove_if(rm);
  EXPECT_TRUE(m.empty());
  EXPECT_GE(m.capacity(), 1000u);  // removing keeps the buffers
}

TEST(GaussianMap, ZeroSemanticWidthAndErrors) {
  GaussianMap m(0);
  add_numbered(m, 1);
  EXPECT_EQ(m.semantic_bytes(), 0u);
  EXPECT_THROW(GaussianMap(-1), Error);
  EXPECT_THROW(m.remove_if({1, 0}), Error);
  GaussianMap other(3);
  EXPECT_THROW(m.append(other), Error);
}
