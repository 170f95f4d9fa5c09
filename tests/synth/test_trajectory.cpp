#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <hierslam/se3.h>
#include <hierslam/synth.h>

#include "synth/scene.h"
#include "synth_test_util.h"

using namespace hierslam;

namespace {

SynthOptions small_options(uint64_t seed) {
  SynthOptions o;
  o.width = 64;
  o.height = 48;
  o.seed = seed;
  return o;
}

}  // namespace

TEST(SynthTrajectory, MovesLikeAHandHeldCamera) {
  for (const uint64_t seed : {1, 2, 3}) {
    const SynthScene scene(small_options(seed));
    double max_step = 0, max_angle = 0, sum_step = 0;
    const int frames = 2000;
    Mat4 previous = scene.camera_to_world(0);
    for (int i = 1; i < frames; ++i) {
      const Mat4 T = scene.camera_to_world(i);
      ASSERT_TRUE(is_valid_rigid(T, 1e-9)) << "frame " << i;
      const Mat4 relative = se3_inverse(previous) * T;
      const double step = relative.block<3, 1>(0, 3).norm();
      const double angle = so3_log(relative.block<3, 3>(0, 0)).norm();
      max_step = std::max(max_step, step);
      max_angle = std::max(max_angle, angle);
      sum_step += step;
      previous = T;
    }
    const double mean_step = sum_step / (frames - 1);
    EXPECT_LT(max_step, 0.02) << "seed " << seed;
    EXPECT_LT(max_angle * 180 / M_PI, 1.0) << "seed " << seed;
    EXPECT_GT(mean_step, 0.002) << "seed " << seed;  // it does move
    EXPECT_LT(mean_step, 0.015) << "seed " << seed;
  }
}

TEST(SynthTrajectory, StaysInsideTheRoomAndClearOfEverything) {
  for (const uint64_t seed : {1, 4}) {
    const SynthScene scene(small_options(seed));
    const synth::SceneLayout layout = synth::build_scene(scene.classes(), seed);
    const synth::Room& r = layout.room;
    double min_clearance = 1e9;
    for (int i = 0; i < 3000; i += 10) {
      const Eigen::Vector3d c = scene.camera_to_world(i).block<3, 1>(0, 3);
      const double to_wall = std::min({c.x(), r.size_x - c.x(), c.y(), r.size_y - c.y()});
      EXPECT_GE(to_wall, 0.5) << "frame " << i;
      EXPECT_GT(c.z(), 1.0);
      EXPECT_LT(c.z(), r.height - 0.5);
      for (const auto& p : layout.primitives)
        min_clearance = std::min(min_clearance, synth::signed_distance(p, c));
    }
    EXPECT_GT(min_clearance, 0.25) << "seed " << seed;
  }
}

TEST(SynthTrajectory, LooksAtSurfacesAFewMetresAway) {
  const SynthScene scene(small_options(2));
  std::vector<float> depths;
  for (int i = 0; i < 2000; i += 100) {
    const SynthView view = scene.render(i);
    depths.insert(depths.end(), view.depth.data.begin(), view.depth.data.end());
  }
  std::sort(depths.begin(), depths.end());
  const auto quantile = [&](double q) { return depths[static_cast<size_t>(q * (depths.size() - 1))]; };
  EXPECT_GT(quantile(0.1), 0.5);
  EXPECT_LT(quantile(0.9), 5.0);
}
