// The Vulkan PoseObjective (a tracking iteration on the device: render, tracking loss,
// backward to dL/dxi) against the host objective on the CPU backend, the reference, at poses
// around the true one. Skips without a Vulkan device.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

#include "train/pose_objective.h"
#include "slam/slam_scene.h"

using namespace hierslam;

namespace {

class VulkanTracking : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      raster_ = make_vulkan_rasterizer();
    } catch (const Error& e) {
      GTEST_SKIP() << "no Vulkan device: " << e.what();
    }
    // The CPU reference on one thread (its results do not depend on it; a loaded machine's
    // barrier waits do).
    threads_ = omp_get_max_threads();
    omp_set_num_threads(1);
    frame_ = scene_.frame(2);
    // Pixels without a valid observation: a hole and a NaN.
    for (int y = 4; y < 12; ++y)
      for (int x = 20; x < 40; ++x) frame_.depth.at(x, y, 0) = 0.f;
    frame_.depth.at(7, 30, 0) = std::numeric_limits<float>::quiet_NaN();
    map_ = hierslam::testing::seeded_map(scene_);
  }
  void TearDown() override {
    if (raster_) omp_set_num_threads(threads_);
  }
  Mat4 pose(double dx, double rot) const {
    Vec6 xi;
    xi << dx, -0.5 * dx, 0.3 * dx, rot, -rot, 0.5 * rot;
    return se3_left_update(xi, se3_inverse(*frame_.gt_camera_to_world));
  }

  SynthScene scene_ = hierslam::testing::small_scene(64, 48, 4);
  Frame frame_;
  GaussianMap map_;
  TrackingConfig config_;
  std::unique_ptr<Rasterizer> raster_;
  int threads_ = 1;
};

}  // namespace

TEST_F(VulkanTracking, DeviceObjectiveMatchesTheHostObjective) {
  auto cpu = make_cpu_rasterizer();
  auto host = train::make_host_pose_objective(map_, frame_, *cpu, config_);
  bool on_device = false;
  auto device = train::make_pose_objective(map_, frame_, *raster_, config_, &on_device);
  ASSERT_TRUE(on_device);
  for (const auto& [dx, rot] : {std::pair{0.0, 0.0}, {0.01, 0.0}, {-0.02, 0.01}, {0.005, -0.02}}) {
    SCOPED_TRACE("pose offset " + std::to_string(dx) + " m, " + std::to_string(rot) + " rad");
    const train::PoseLoss c = host->evaluate(pose(dx, rot), true);
    const train::PoseLoss d = device->evaluate(pose(dx, rot), true);
    ASSERT_GT(c.masked_pixels, 500u);
    EXPECT_EQ(d.valid_pixels, c.valid_pixels);
    // A pixel whose silhouette sits within float noise of the threshold may flip.
    EXPECT_LE(std::abs(double(d.masked_pixels) - double(c.masked_pixels)), 0.001 * double(c.masked_pixels) + 1);
    // Measured on lavapipe: values within 6e-8, gradients within 3.3e-4 (one pose; 3e-7 at
    // the others), the same masks.
    EXPECT_NEAR(d.value, c.value, 1e-5 * c.value);
    EXPECT_LT((d.gradient - c.gradient).norm(), 1e-3 * c.gradient.norm()) << "device " << d.gradient.transpose()
                                                                          << "\ncpu    " << c.gradient.transpose();
    const train::PoseLoss value_only = device->evaluate(pose(dx, rot), false);
    EXPECT_EQ(value_only.value, d.value);
    EXPECT_TRUE(value_only.gradient.isZero());
  }
}

TEST_F(VulkanTracking, EvaluationsSendOnlyTheLossAndTheGradient) {
  bool on_device = false;
  auto device = train::make_pose_objective(map_, frame_, *raster_, TrackingConfig{}, &on_device);
  ASSERT_TRUE(on_device);
  const uint64_t before = raster_->transferred_bytes();
  const int evaluations = 5;
  for (int i = 0; i < evaluations; ++i) device->evaluate(pose(0.002 * i, 0.0), true);
  const double per_evaluation = double(raster_->transferred_bytes() - before) / evaluations;
  std::printf("bytes per tracking evaluation on the device: %.0f (64x48)\n", per_evaluation);
  // Key and visible counts, the loss and two counts, dL/dxi: 44 bytes.
  EXPECT_LE(per_evaluation, 4.0 * 2 + 4 * 3 + 4 * 6 + 16);
}

TEST_F(VulkanTracking, AFrameOfTheWrongSizeIsAClearError) {
  Frame small = frame_;
  small.color = ImageF(32, 24, 3);
  small.depth = ImageF(32, 24, 1);
  try {
    train::make_pose_objective(map_, small, *raster_, TrackingConfig{});
    FAIL() << "a frame of the wrong size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("32x24x3"), std::string::npos) << e.what();
  }
}

TEST_F(VulkanTracking, TheObjectiveHoldsTheResidentMap) {
  // While a device objective lives, the rasterizer's resident map is its copy: the rasterizer
  // refuses to render, and no second device loop starts; afterwards both work again.
  const Camera camera{frame_.intrinsics, pose(0.0, 0.0)};
  {
    auto device = train::make_pose_objective(map_, frame_, *raster_, TrackingConfig{});
    try {
      raster_->forward(map_, camera, RasterSettings{});
      FAIL() << "the rasterizer rendered while a device objective held its map";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("a device pose objective holds the resident map"), std::string::npos)
          << e.what();
    }
    EXPECT_THROW(train::make_pose_objective(map_, frame_, *raster_, TrackingConfig{}), Error);
  }
  EXPECT_NO_THROW(raster_->forward(map_, camera, RasterSettings{}));
  auto again = train::make_pose_objective(map_, frame_, *raster_, TrackingConfig{});
  EXPECT_GT(again->evaluate(camera.world_to_camera, false).value, 0.0);
}
