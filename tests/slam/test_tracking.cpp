// Tracking on a generated scene: each optimizer recovers a known perturbation of a pose.
#include <gtest/gtest.h>

#include <cmath>

#include <hierslam/tracking.h>

#include "slam_scene.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

struct PoseError {
  double translation_m, rotation_deg;
};

PoseError pose_error(const Mat4& estimate_w2c, const Mat4& truth_c2w) {
  const Mat4 d = estimate_w2c * truth_c2w;  // identity when exact
  return {d.topRightCorner<3, 1>().norm(), so3_log(d.topLeftCorner<3, 3>()).norm() * 180 / M_PI};
}

}  // namespace

TEST(Tracking, LossMasksAndGradients) {
  const SynthScene scene = small_scene();
  const GaussianMap map = seeded_map(scene);
  const Frame f = scene.frame(0);
  auto raster = make_cpu_rasterizer();
  RasterSettings s;
  const RenderResult r = raster->forward(map, Camera{f.intrinsics, se3_inverse(*f.gt_camera_to_world)}, s);
  TrackingConfig cfg;
  RenderGradInput grad;
  const TrackingLoss loss = tracking_loss(r, f, cfg, &grad);
  EXPECT_EQ(loss.valid_pixels, f.depth.pixels());
  EXPECT_GT(loss.masked_pixels, loss.valid_pixels * 8 / 10);
  EXPECT_GT(loss.value, 0.0);
  // Pixels outside the mask get no gradient.
  for (size_t p = 0; p < r.silhouette.pixels(); ++p)
    if (!(r.silhouette.data[p] > 0.99f)) EXPECT_EQ(grad.depth.data[p], 0.f);
  EXPECT_THROW(make_pose_optimizer("sgd"), std::runtime_error);
}

class TrackingRecovers : public ::testing::TestWithParam<std::string> {};

TEST_P(TrackingRecovers, KnownPerturbation) {
  const SynthScene scene = small_scene(240, 180);  // smaller images leave the pose weakly constrained
  auto raster = make_cpu_rasterizer();
  static const GaussianMap map = mapped_first_frame(scene, *raster, 150);
  auto tracker = make_pose_optimizer(GetParam());
  TrackingConfig cfg;
  cfg.optimizer = GetParam();
  for (int frame : {0}) {  // later frames are covered by the end-to-end ATE test
    const Frame f = scene.frame(frame);
    const Mat4 truth = se3_inverse(*f.gt_camera_to_world);
    Vec6 xi;
    xi << 0.004, -0.0025, 0.002, 0.0025, -0.0015, 0.001;  // ~5 mm, ~0.2 degrees: a bad prediction
    const Mat4 start = se3_left_update(xi, truth);
    const TrackingResult r = tracker->track(map, f, start, *raster, cfg);
    const PoseError before = pose_error(start, *f.gt_camera_to_world);
    const PoseError after = pose_error(r.world_to_camera, *f.gt_camera_to_world);
    SCOPED_TRACE("frame " + std::to_string(frame));
    EXPECT_FALSE(r.failed) << r.failure;
    EXPECT_LT(after.translation_m, 0.0015) << "from " << before.translation_m;
    EXPECT_LT(after.rotation_deg, 0.05) << "from " << before.rotation_deg;
    EXPECT_LT(r.final_loss, r.initial_loss);
    std::printf("[%s] frame %d: %.2f mm %.3f deg -> %.2f mm %.3f deg, %d renders\n",
                GetParam().c_str(), frame, before.translation_m * 1e3, before.rotation_deg,
                after.translation_m * 1e3, after.rotation_deg, r.renders);
  }
}

INSTANTIATE_TEST_SUITE_P(Optimizers, TrackingRecovers,
                         ::testing::Values(std::string("adam"), std::string("ceres")));

TEST(Tracking, ConstantVelocity) {
  const Mat4 a = se3_exp((Vec6() << 0, 0, 0, 0, 0, 0).finished());
  const Mat4 b = se3_exp((Vec6() << 0.01, 0, 0, 0, 0.01, 0).finished());
  const Mat4 c = predict_constant_velocity(a, b);
  EXPECT_LT((c - b * b).norm(), 1e-12);
}
