// The Ceres tracker: its SE(3) manifold, the half-resolution frames of its pyramid, and
// tracking on a generated scene (160x120, map seeded from frame 0): a known perturbation of
// frame 0's pose is recovered, frames 1-3 are tracked from the constant-velocity prediction,
// and the renders it takes are compared with 40 Adam iterations.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>

#include <hierslam/map_init.h>
#include <hierslam/synth.h>
#include <hierslam/tracking.h>

#include "pose_error.h"
#include "slam/tracking/frame_pyramid.h"
#include "slam/tracking/optimizers.h"
#include "slam/tracking/se3_manifold.h"

using namespace hierslam;
using namespace hierslam::tracking;

namespace {

constexpr double kPi = 3.14159265358979323846;

Mat4 some_pose() {
  Vec6 xi;
  xi << 0.3, -0.2, 1.1, 0.4, -0.9, 0.25;
  return se3_exp(xi);
}

using hierslam::testing::PoseError;
using hierslam::testing::pose_error;

/// A generated room at 160x120 and a map seeded from frame 0 at its ground-truth pose, with
/// two sets of observations of frames 0-3:
///  - `raycast`: the scene's own ray-cast frames. The freshly seeded map (opacity 0.5, one
///    Gaussian per pixel, never optimised) renders them with a depth bias (about -5 cm at 2 m
///    where its Gaussians overlap on slanted surfaces), so the L1 optimum itself lies about
///    3 cm from the true pose, for any optimizer: these compare the trackers;
///  - `rendered`: the map's own renders at the true poses (depth where the silhouette > 0.5),
///    whose loss is 0 at the truth: these test that the tracker finds the optimum.
struct Fixture {
  SynthScene scene;
  GaussianMap map;
  std::vector<Frame> raycast, rendered;
  std::vector<Mat4> truth;  // T_cw

  Fixture() : scene(options()) {
    // ctest runs the tests side by side on a 2-core machine: one thread each is faster there
    // (the results do not depend on the thread count).
    omp_set_num_threads(1);
    for (int i = 0; i < 4; ++i) {
      SynthView v = scene.render(i);
      Frame f;
      f.index = i;
      f.timestamp = i;
      f.intrinsics = scene.intrinsics();
      f.color = std::move(v.color);
      f.depth = std::move(v.depth);
      truth.push_back(se3_inverse(v.camera_to_world));
      raycast.push_back(std::move(f));
    }
    add_gaussians_from_depth(map, raycast[0].color, raycast[0].depth, raycast[0].intrinsics,
                             se3_inverse(truth[0]));
    auto raster = make_cpu_rasterizer();
    RasterSettings settings;
    settings.render_semantics = false;
    for (int i = 0; i < 4; ++i) {
      Frame f = raycast[size_t(i)];
      const RenderResult r = raster->forward(map, Camera{f.intrinsics, truth[size_t(i)]}, settings);
      f.color = r.color;
      for (size_t p = 0; p < r.depth.pixels(); ++p)
        f.depth.data[p] = r.silhouette.data[p] > 0.5f ? r.depth.data[p] : 0.f;
      rendered.push_back(std::move(f));
    }
  }
  static SynthOptions options() {
    SynthOptions o;
    o.frames = 4;
    o.width = 160;
    o.height = 120;
    o.seed = 3;
    return o;
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

/// 2 cm and 1 degree, in directions that mix every axis.
Mat4 perturbed(const Mat4& T) {
  Vec6 xi;
  xi.head<3>() = Eigen::Vector3d(1.0, -0.5, 0.7).normalized() * 0.02;
  xi.tail<3>() = Eigen::Vector3d(0.3, 1.0, -0.4).normalized() * (kPi / 180);
  return se3_exp(xi) * T;
}

}  // namespace

TEST(Se3LeftManifold, PlusIsTheLeftUpdateAndMinusItsInverse) {
  Se3LeftManifold m;
  double x[7], y[7], d[6] = {0.01, -0.02, 0.03, 0.05, -0.04, 0.02}, back[6];
  const Mat4 T = some_pose();
  pose_to_parameters(T, x);
  EXPECT_TRUE(parameters_to_pose(x).isApprox(T, 1e-12));
  ASSERT_TRUE(m.Plus(x, d, y));
  Vec6 xi;
  for (int k = 0; k < 6; ++k) xi[k] = d[k];
  EXPECT_TRUE(parameters_to_pose(y).isApprox(se3_left_update(xi, T), 1e-12));
  ASSERT_TRUE(m.Minus(y, x, back));
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(back[k], d[k], 1e-12);
}

TEST(Se3LeftManifold, JacobiansMatchFiniteDifferencesAndCompose) {
  Se3LeftManifold m;
  double x[7];
  pose_to_parameters(some_pose(), x);
  double P[42], M[42];
  ASSERT_TRUE(m.PlusJacobian(x, P));
  ASSERT_TRUE(m.MinusJacobian(x, M));
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {  // d Plus / d delta_k
    double d[6] = {0, 0, 0, 0, 0, 0}, up[7], down[7];
    d[k] = h;
    m.Plus(x, d, up);
    d[k] = -h;
    m.Plus(x, d, down);
    for (int a = 0; a < 7; ++a) EXPECT_NEAR(P[6 * a + k], (up[a] - down[a]) / (2 * h), 1e-8) << a << ", " << k;
  }
  // d Minus(y, x) / dy along the tangent directions of the quaternion's sphere and t.
  for (int a = 0; a < 7; ++a) {
    double up[7], down[7], mu[6], md[6];
    std::copy(x, x + 7, up);
    std::copy(x, x + 7, down);
    up[a] += h, down[a] -= h;
    // parameters_to_pose normalises q, so the radial part of dq does not count, and
    // MinusJacobian maps it to 0 too (M(q)^T q = 0).
    m.Minus(up, x, mu);
    m.Minus(down, x, md);
    for (int k = 0; k < 6; ++k) {
      double expected = (mu[k] - md[k]) / (2 * h);
      EXPECT_NEAR(M[7 * k + a], expected, 1e-6) << k << ", " << a;
    }
  }
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) {
      double v = 0;
      for (int a = 0; a < 7; ++a) v += M[7 * r + a] * P[6 * a + c];
      EXPECT_NEAR(v, r == c ? 1.0 : 0.0, 1e-12);
    }
}

TEST(FramePyramid, HalvesWithValidityAwareDepth) {
  Frame f;
  f.intrinsics = {100, 100, 2, 1, 5, 3};
  f.color = ImageF(5, 3, 3);
  f.depth = ImageF(5, 3, 1);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) {
      for (int c = 0; c < 3; ++c) f.color.at(x, y, c) = float(x + 10 * y + 100 * c);
      f.depth.at(x, y) = float(1 + x + y);
    }
  f.depth.at(0, 0) = 0;  // invalid: left out of the average
  f.depth.at(2, 0) = f.depth.at(3, 0) = f.depth.at(2, 1) = f.depth.at(3, 1) = 0;  // all invalid
  const Frame h = downscale_frame(f);
  const Intrinsics k = f.intrinsics.scaled(0.5);
  EXPECT_EQ(h.intrinsics.width, 3);
  EXPECT_EQ(h.intrinsics.height, 2);
  EXPECT_EQ(h.color.width, 3);
  EXPECT_EQ(h.depth.height, 2);
  EXPECT_DOUBLE_EQ(h.intrinsics.cx, k.cx);
  EXPECT_DOUBLE_EQ(h.intrinsics.fx, 50);
  EXPECT_FLOAT_EQ(h.color.at(0, 0, 1), (0 + 1 + 10 + 11) / 4.f + 100);
  EXPECT_FLOAT_EQ(h.color.at(2, 0, 0), (4 + 14) / 2.f);  // the odd last column
  EXPECT_FLOAT_EQ(h.color.at(1, 1, 2), (22 + 23) / 2.f + 200);  // the odd last row
  EXPECT_FLOAT_EQ(h.depth.at(0, 0), (2 + 2 + 3) / 3.f);
  EXPECT_FLOAT_EQ(h.depth.at(1, 0), 0.f);
  EXPECT_FLOAT_EQ(h.depth.at(2, 1), 7.f);
  EXPECT_EQ(frame_pyramid(f, 2).size(), 3u);
  EXPECT_EQ(frame_pyramid(f, 2)[2].depth.width, 2);
}

TEST(CeresTracker, RecoversAPerturbationOfFrameZero) {
  const Fixture& fx = fixture();
  auto raster = make_cpu_rasterizer();
  auto ceres = make_ceres_tracker();
  EXPECT_EQ(ceres->name(), "ceres");
  const int setups[3][2] = {{0, 1}, {1, 1}, {0, 2}};  // pyramid levels, pixel stride
  for (const auto& setup : setups) {
    const int levels = setup[0];
    SCOPED_TRACE("pyramid levels " + std::to_string(levels) + ", stride " + std::to_string(setup[1]));
    TrackingConfig config;
    config.optimizer = "ceres";
    config.pyramid_levels = levels;
    config.pixel_stride = setup[1];
    const Mat4 start = perturbed(fx.truth[0]);
    const TrackingResult r = ceres->track(fx.map, fx.rendered[0], start, *raster, config);
    const PoseError before = pose_error(start, fx.truth[0]);
    const PoseError after = pose_error(r.world_to_camera, fx.truth[0]);
    std::printf("[ceres] perturbation %.1f mm / %.2f deg -> %.4f mm / %.5f deg, %d iterations, "
                "%d renders, loss %.1f -> %.2f, %.2f s (pyramid %d, stride %d)\n",
                1e3 * before.translation, before.degrees, 1e3 * after.translation, after.degrees,
                r.iterations, r.renders, r.initial_loss, r.final_loss, r.seconds, levels, setup[1]);
    EXPECT_LT(after.translation, 2e-3);
    EXPECT_LT(after.degrees, 0.1);
    EXPECT_LT(r.final_loss, 1e-2 * r.initial_loss);
    EXPECT_LE(r.renders, 16);  // a quarter of the 41 renders of 40 Adam iterations
    EXPECT_FALSE(r.failed) << r.failure;
    EXPECT_GT(r.masked_pixels, r.valid_pixels / 2);
  }
}

namespace {

struct SequenceRun {
  double worst_mm = 0, worst_deg = 0;
  int renders = 0;
  std::vector<double> losses;
};

/// Frames 1-3 from the constant-velocity prediction (the identity motion for frame 1).
SequenceRun track_frames(const Fixture& fx, const std::vector<Frame>& frames, PoseOptimizer& optimizer,
                         const char* what) {
  auto raster = make_cpu_rasterizer();
  TrackingConfig config;
  config.optimizer = optimizer.name();
  config.iterations = 40;
  SequenceRun out;
  std::vector<Mat4> poses = {fx.truth[0]};
  for (size_t i = 1; i < 4; ++i) {
    const Mat4 initial = i == 1 ? poses[0] : predict_constant_velocity(poses[i - 2], poses.back());
    const TrackingResult r = optimizer.track(fx.map, frames[i], initial, *raster, config);
    EXPECT_FALSE(r.failed) << optimizer.name() << " frame " << i << ": " << r.failure;
    const PoseError e = pose_error(r.world_to_camera, fx.truth[i]);
    const PoseError moved = pose_error(initial, fx.truth[i]);
    std::printf("[%s %s] frame %zu: start %.2f mm / %.3f deg -> %.4f mm / %.5f deg, loss %.1f, "
                "%d renders, %.2f s\n", what, optimizer.name().c_str(), i, 1e3 * moved.translation,
                moved.degrees, 1e3 * e.translation, e.degrees, r.final_loss, r.renders, r.seconds);
    out.worst_mm = std::max(out.worst_mm, 1e3 * e.translation);
    out.worst_deg = std::max(out.worst_deg, e.degrees);
    out.renders += r.renders;
    out.losses.push_back(r.final_loss);
    poses.push_back(r.world_to_camera);
  }
  std::printf("[%s %s] %d renders, worst %.4f mm / %.5f deg\n", what, optimizer.name().c_str(),
              out.renders, out.worst_mm, out.worst_deg);
  return out;
}

}  // namespace

TEST(CeresTracker, TracksFramesOneToThreeWithAQuarterOfAdamsRenders) {
  const Fixture& fx = fixture();
  auto ceres = make_ceres_tracker();
  auto adam = make_adam_tracker();
  const SequenceRun c = track_frames(fx, fx.rendered, *ceres, "rendered");
  const SequenceRun a = track_frames(fx, fx.rendered, *adam, "rendered");
  EXPECT_LT(c.worst_mm, 2.0);
  EXPECT_LT(c.worst_deg, 0.1);
  EXPECT_LE(c.worst_mm, a.worst_mm);
  EXPECT_LE(4 * c.renders, a.renders);
}

TEST(CeresTracker, ReachesAdamsLossOnRayCastFrames) {
  // The optimum of the seeded map's loss is ~3 cm from the truth here (see Fixture): both
  // trackers end there; Ceres must reach the same loss as 40 Adam steps or lower, with fewer
  // renders, and stay in that basin.
  const Fixture& fx = fixture();
  auto ceres = make_ceres_tracker();
  auto adam = make_adam_tracker();
  const SequenceRun c = track_frames(fx, fx.raycast, *ceres, "raycast");
  const SequenceRun a = track_frames(fx, fx.raycast, *adam, "raycast");
  for (size_t i = 0; i < c.losses.size(); ++i) EXPECT_LE(c.losses[i], 1.01 * a.losses[i]) << "frame " << i + 1;
  EXPECT_LT(c.worst_mm, 50.0);
  EXPECT_LT(c.renders, a.renders);
}

TEST(CeresTracker, ReportsAFailedTrackWhenTheMapIsOutOfView) {
  const Fixture& fx = fixture();
  auto raster = make_cpu_rasterizer();
  Vec6 turn = Vec6::Zero();
  turn[4] = kPi;  // looking backwards: nothing of the map is in front of the camera
  const Mat4 start = se3_exp(turn) * fx.truth[0];
  const TrackingResult r = make_ceres_tracker()->track(fx.map, fx.rendered[0], start, *raster, TrackingConfig{});
  EXPECT_TRUE(r.failed);
  EXPECT_FALSE(r.failure.empty());
  EXPECT_TRUE(r.world_to_camera.isApprox(start));
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.renders, 1);
}
