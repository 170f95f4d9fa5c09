// The mapping step's window: only the Gaussians a view may see are optimised (the result must
// be the whole map's, bit for bit).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <hierslam/rasterizer.h>
#include <hierslam/se3.h>

#include "train/map_optimizer.h"
#include "slam/mapping/mapper.h"
#include "slam/mapping/window_visibility.h"
#include "slam_scene.h"

namespace hierslam {
namespace {

std::vector<slam::WindowView> window_of(const SynthScene& scene, std::initializer_list<int> frames) {
  std::vector<slam::WindowView> window;
  for (int t : frames) {
    const Frame f = scene.frame(t);
    window.push_back({f.color, f.depth, Camera{f.intrinsics, se3_inverse(*f.gt_camera_to_world)}, f.labels});
  }
  return window;
}

bool same_floats(const float* a, const float* b, size_t n) { return n == 0 || std::memcmp(a, b, n * sizeof(float)) == 0; }

void expect_identical(const GaussianMap& a, const GaussianMap& b) {
  ASSERT_EQ(a.size(), b.size());
  const size_t N = a.size(), D = size_t(a.semantic_dims());
  EXPECT_TRUE(same_floats(a.means(), b.means(), 3 * N));
  EXPECT_TRUE(same_floats(a.log_radii(), b.log_radii(), N));
  EXPECT_TRUE(same_floats(a.colors(), b.colors(), 3 * N));
  EXPECT_TRUE(same_floats(a.opacity_logits(), b.opacity_logits(), N));
  EXPECT_TRUE(same_floats(a.semantics(), b.semantics(), D * N));
}

// Frame 0's map, the map of a later frame the window does not look at, Gaussians behind the
// camera, and a few below the prune threshold on both sides.
GaussianMap map_partly_in_view(const SynthScene& scene) {
  GaussianMap map = testing::seeded_map(scene, 0.f);
  const Frame late = scene.frame(scene.options().frames - 1);
  add_gaussians_from_depth(map, late.color, late.depth, late.intrinsics, *late.gt_camera_to_world);
  const size_t n = map.size();
  for (size_t i = 0; i < n; i += 2) {  // a copy far away
    float m[3] = {map.means()[3 * i], map.means()[3 * i + 1], map.means()[3 * i + 2] - 30.f};
    map.add(m, map.log_radii()[i], map.colors() + 3 * i, map.opacity_logits()[i]);
  }
  for (size_t i = 0; i < map.size(); i += 13) map.opacity_logits()[i] = -9.f;  // prune: opacity < 0.005
  return map;
}

TEST(MappingWindow, OptimisingTheGaussiansInViewGivesTheWholeMapsResultBitForBit) {
  const SynthScene scene = testing::small_scene(64, 48, 40);
  const GaussianMap start = map_partly_in_view(scene);
  const auto window = window_of(scene, {0, 2});
  const std::vector<unsigned char> seen = slam::seen_by_window(start, window);
  const size_t seen_count = size_t(std::count(seen.begin(), seen.end(), 1));
  ASSERT_GT(seen_count, start.size() / 4);
  ASSERT_LT(seen_count, start.size() * 3 / 4) << "the test needs Gaussians on both sides";

  auto raster = make_cpu_rasterizer();
  MappingConfig mc;
  mc.iterations = 8;
  mc.prune_iterations = {0, 4};
  {
    GaussianMap part = start, whole = start;
    const slam::MappingStats a = slam::optimize_map(part, window, *raster, mc, 2.0, 5, 3);
    const slam::MappingStats b = slam::optimize_map(whole, window, *raster, mc, 2.0, 5, 3, nullptr, /*whole_map=*/true);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.pruned, b.pruned);
    EXPECT_GT(a.pruned, 0u);
    EXPECT_EQ(a.final_loss, b.final_loss);
    expect_identical(part, whole);
    EXPECT_LT(part.size(), start.size());
  }
}

TEST(MappingWindow, NoGaussianARasterizerRendersIsLeftOut) {
  // Gaussians scattered in and around frame 0's view, some far outside and behind, of many
  // sizes: each one that gets a gradient through the render must be flagged as seen.
  const SynthScene scene = testing::small_scene(64, 48, 2);
  const Frame f = scene.frame(0);
  const Camera camera{f.intrinsics, se3_inverse(*f.gt_camera_to_world)};
  const Mat4 c2w = *f.gt_camera_to_world;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  GaussianMap map(0);
  for (int i = 0; i < 3000; ++i) {
    const double z = 0.06 + 3 * (u(rng) + 1);
    // Up to 2.5x the half-field of view sideways: many just outside the border.
    const double x = 2.5 * u(rng) * z * f.intrinsics.cx / f.intrinsics.fx;
    const double y = 2.5 * u(rng) * z * f.intrinsics.cy / f.intrinsics.fy;
    const Eigen::Vector4d w = c2w * Eigen::Vector4d(x, y, i % 10 == 0 ? -z : z, 1);
    const float mean[3] = {float(w.x()), float(w.y()), float(w.z())};
    const float color[3] = {0.5f, 0.5f, 0.5f};
    map.add(mean, float(std::log(0.002 + 0.3 * (u(rng) + 1) * (u(rng) + 1))), color, -3.f);
  }
  const std::vector<unsigned char> seen = slam::seen_by_window(map, {{f.color, f.depth, camera, {}}});
  auto raster = make_cpu_rasterizer();
  const RenderResult r = raster->forward(map, camera, RasterSettings{});
  RenderGradInput g;
  g.color = ImageF(r.color.width, r.color.height, 3, 1.f);
  const MapGradients grad = raster->backward(map, camera, RasterSettings{}, r, g);
  size_t rendered = 0, flagged = 0;
  for (size_t i = 0; i < map.size(); ++i) {
    const bool touches = grad.colors[3 * i] != 0.f;
    rendered += touches;
    flagged += seen[i];
    if (touches) EXPECT_TRUE(seen[i]) << "Gaussian " << i << " renders but is not flagged";
  }
  EXPECT_GT(rendered, 300u);
  EXPECT_LT(flagged, map.size() * 3 / 4) << "the test is conservative to the point of keeping everything";
  EXPECT_LT(double(flagged), 1.5 * double(rendered)) << "far more flagged than rendered";
}

TEST(MappingWindow, ThePrunePredicateTakesEveryCoordinateOfTheMean) {
  GaussianMap map(0);
  const float color[3] = {0.5f, 0.5f, 0.5f};
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const float means[5][3] = {{0, 0, 1}, {nan, 0, 1}, {0, nan, 1}, {0, 0, inf}, {0, 0, 1}};
  for (const auto& m : means) map.add(m, -3.f, color, 0.f);
  map.log_radii()[4] = nan;
  EXPECT_EQ(train::prune_flags(map, -10.f, 10.f), (std::vector<unsigned char>{0, 1, 1, 1, 1}));
}

}  // namespace
}  // namespace hierslam
