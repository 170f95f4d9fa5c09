// The alignment stage (render_alignment.h, tracker_align.cpp) and the Gauss-Newton tracker
// (tracker_gn.cpp) on a generated scene at 160x120 with a map seeded from frame 0: the
// alignment's Jacobians against finite differences, the alignment alone recovering the motion
// to frames 1-3 from the map's own renders, Adam and Gauss-Newton behind it on the scene's
// ray-cast frames against 40 Adam steps, a failed track reported, Gauss-Newton recovering a
// perturbation.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>

#include <hierslam/tracking.h>

#include "pose_error.h"
#include "slam/tracking/optimizers.h"
#include "slam/tracking/render_alignment.h"
#include "slam_scene.h"

using namespace hierslam;
using namespace hierslam::tracking;

namespace {

constexpr double kPi = 3.14159265358979323846;

using hierslam::testing::PoseError;
using hierslam::testing::pose_error;

/// Frames 0-3 of the scene twice: as ray-cast (`raycast`) and as the seeded map's own renders
/// at the true poses (`rendered`, the blended depth where the silhouette > 0.5, as the tracking
/// loss compares it), whose loss is 0 at the truth; and `surface`, the renders with the depth
/// normalised by the silhouette (the surface the alignment's target holds), whose alignment
/// optimum is the truth.
struct Fixture {
  SynthScene scene = hierslam::testing::small_scene(160, 120, 4);
  GaussianMap map = hierslam::testing::seeded_map(scene);
  std::vector<Frame> raycast, rendered, surface;
  std::vector<Mat4> truth;  // T_cw

  Fixture() {
    omp_set_num_threads(1);  // ctest runs tests side by side on 2 cores
    auto raster = make_cpu_rasterizer();
    RasterSettings settings;
    settings.render_semantics = false;
    for (int i = 0; i < 4; ++i) {
      Frame f = scene.frame(i);
      truth.push_back(se3_inverse(*f.gt_camera_to_world));
      Frame r = f;
      const RenderResult render = raster->forward(map, Camera{f.intrinsics, truth.back()}, settings);
      r.color = render.color;
      Frame n = r;
      for (size_t p = 0; p < render.depth.pixels(); ++p) {
        const float s = render.silhouette.data[p];
        r.depth.data[p] = s > 0.5f ? render.depth.data[p] : 0.f;
        n.depth.data[p] = s > 0.5f ? render.depth.data[p] / s : 0.f;
      }
      raycast.push_back(std::move(f));
      rendered.push_back(std::move(r));
      surface.push_back(std::move(n));
    }
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

RenderResult render_at(const Fixture& fx, const Mat4& world_to_camera) {
  RasterSettings settings;
  settings.render_semantics = false;
  return make_cpu_rasterizer()->forward(fx.map, Camera{fx.raycast[0].intrinsics, world_to_camera}, settings);
}

}  // namespace

TEST(RenderAlignment, JacobiansMatchFiniteDifferences) {
  const Fixture& fx = fixture();
  AlignmentSettings settings;
  settings.levels = 2;
  const auto targets = alignment_targets(render_at(fx, fx.truth[0]), fx.raycast[0].intrinsics, settings);
  ASSERT_EQ(targets.size(), 2u);
  EXPECT_EQ(targets[1].depth.width, 80);
  // Frame 2 against frame 0's render, at a motion off the true one by a few mm and a degree.
  Vec6 off;
  off << 0.004, -0.003, 0.002, 0.01, -0.015, 0.008;
  const Mat4 M = se3_exp(off) * fx.truth[0] * se3_inverse(fx.truth[2]);
  const double h = 1e-6;
  int tested = 0, disagree = 0;
  for (int y = 0; y < 120; y += 3)
    for (int x = 0; x < 160; x += 3) {
      Eigen::Vector2d r;
      Eigen::Matrix<double, 2, 6> J;
      if (!alignment_residual(targets[0], fx.raycast[2], x, y, M, 1.0, &r, &J)) continue;
      for (int k = 0; k < 6; ++k) {
        Vec6 e = Vec6::Zero();
        e[k] = h;
        Eigen::Vector2d up, down;
        if (!alignment_residual(targets[0], fx.raycast[2], x, y, se3_exp(e) * M, 1.0, &up, nullptr) ||
            !alignment_residual(targets[0], fx.raycast[2], x, y, se3_exp(-e) * M, 1.0, &down, nullptr))
          continue;
        const Eigen::Vector2d fd = (up - down) / (2 * h);
        for (int row = 0; row < 2; ++row) {
          ++tested;
          // The interpolant's slope jumps where a sample crosses a pixel boundary; such a
          // crossing within +-h is rare, and counted rather than failed.
          if (std::abs(fd[row] - J(row, k)) > 1e-4 * (1 + std::abs(J(row, k)))) ++disagree;
        }
      }
    }
  std::printf("[align] %d derivatives tested, %d disagree\n", tested, disagree);
  EXPECT_GT(tested, 10000);
  EXPECT_LE(disagree, tested / 200);
}

TEST(RenderAlignment, RecoversTheMotionToTheMapsOwnRenders) {
  const Fixture& fx = fixture();
  AlignmentSettings settings;
  const auto targets = alignment_targets(render_at(fx, fx.truth[0]), fx.raycast[0].intrinsics, settings);
  for (int i = 1; i < 4; ++i) {
    const AlignmentResult a = align_to_targets(targets, fx.surface[size_t(i)], settings);
    const Mat4 estimate = se3_inverse(a.motion) * fx.truth[0];
    const PoseError start = pose_error(fx.truth[0], fx.truth[size_t(i)]);
    const PoseError e = pose_error(estimate, fx.truth[size_t(i)]);
    std::printf("[align] frame %d: %.2f mm / %.3f deg from frame 0 -> %.3f mm / %.4f deg, %d iterations, "
                "%zu correspondences\n", i, 1e3 * start.translation, start.degrees, 1e3 * e.translation,
                e.degrees, a.iterations, a.correspondences);
    EXPECT_LT(e.translation, 1e-3) << "frame " << i;
    EXPECT_LT(e.degrees, 0.05) << "frame " << i;
    EXPECT_GT(a.correspondences, 5000u);
  }
}

TEST(AlignTracker, ReachesAdamsLossOnRayCastFramesWithAFractionOfItsRenders) {
  const Fixture& fx = fixture();
  auto raster = make_cpu_rasterizer();
  TrackingConfig adam_config, align_config;
  adam_config.iterations = 40;
  align_config.align = true;
  align_config.iterations = 5;
  auto adam = make_adam_tracker();
  auto align = make_pose_optimizer("adam");
  EXPECT_EQ(align->name(), "adam");
  for (int i = 1; i < 4; ++i) {
    const TrackingResult a = adam->track(fx.map, fx.raycast[size_t(i)], fx.truth[0], *raster, adam_config);
    const TrackingResult g = align->track(fx.map, fx.raycast[size_t(i)], fx.truth[0], *raster, align_config);
    const PoseError ea = pose_error(a.world_to_camera, fx.truth[size_t(i)]);
    const PoseError eg = pose_error(g.world_to_camera, fx.truth[size_t(i)]);
    std::printf("[align] frame %d from frame 0's pose: adam %.2f mm / %.3f deg, loss %.2f, %d renders; "
                "align %.2f mm / %.3f deg, loss %.2f, %d renders\n", i, 1e3 * ea.translation, ea.degrees,
                a.final_loss, a.renders, 1e3 * eg.translation, eg.degrees, g.final_loss, g.renders);
    EXPECT_FALSE(g.failed) << g.failure;
    EXPECT_EQ(g.renders, 2 + align_config.iterations);
    EXPECT_LE(g.final_loss, 1.02 * a.final_loss) << "frame " << i;
    EXPECT_LE(eg.translation, ea.translation + 2e-3) << "frame " << i;
  }
}

TEST(AlignTracker, ReportsAFailedTrackWhenTheMapIsOutOfView) {
  const Fixture& fx = fixture();
  auto raster = make_cpu_rasterizer();
  Vec6 turn = Vec6::Zero();
  turn[4] = kPi;  // looking backwards: nothing of the map is in front of the camera
  const Mat4 start = se3_exp(turn) * fx.truth[0];
  TrackingConfig config;
  config.align = true;
  const TrackingResult r = make_pose_optimizer("adam")->track(fx.map, fx.raycast[0], start, *raster, config);
  EXPECT_TRUE(r.failed);
  EXPECT_FALSE(r.failure.empty());
  EXPECT_TRUE(r.world_to_camera.isApprox(start, 1e-9));
  EXPECT_EQ(r.renders, 2);  // the alignment's and Adam's first, which finds nothing to track
}

TEST(GaussNewtonTracker, RecoversAPerturbationOfFrameZero) {
  const Fixture& fx = fixture();
  auto raster = make_cpu_rasterizer();
  Vec6 xi;
  xi.head<3>() = Eigen::Vector3d(1.0, -0.5, 0.7).normalized() * 0.01;
  xi.tail<3>() = Eigen::Vector3d(0.3, 1.0, -0.4).normalized() * (0.5 * kPi / 180);
  const Mat4 start = se3_exp(xi) * fx.truth[0];
  for (const int stride : {1, 2}) {
    TrackingConfig config;
    config.optimizer = "gn";
    config.iterations = 10;
    config.pixel_stride = stride;
    const TrackingResult r = make_pose_optimizer("gn")->track(fx.map, fx.rendered[0], start, *raster, config);
    const PoseError e = pose_error(r.world_to_camera, fx.truth[0]);
    std::printf("[gn] stride %d: 10 mm / 0.5 deg -> %.4f mm / %.5f deg, %d iterations, %d renders, "
                "loss %.1f -> %.2f\n", stride, 1e3 * e.translation, e.degrees, r.iterations, r.renders,
                r.initial_loss, r.final_loss);
    EXPECT_FALSE(r.failed) << r.failure;
    EXPECT_LT(e.translation, 1e-3);
    EXPECT_LT(e.degrees, 0.05);
    EXPECT_LT(r.final_loss, 0.05 * r.initial_loss);
    EXPECT_LE(r.renders, 1 + config.iterations);
  }
}

TEST(GaussNewtonTracker, AfterTheAlignmentReachesAdamsLossWithAFifthOfItsRenders) {
  const Fixture& fx = fixture();
  auto raster = make_cpu_rasterizer();
  TrackingConfig adam_config, gn_config;
  adam_config.iterations = 40;
  gn_config.optimizer = "gn";
  gn_config.align = true;
  gn_config.iterations = 4;
  auto adam = make_adam_tracker();
  auto gn = make_pose_optimizer("gn");
  EXPECT_EQ(gn->name(), "gn");
  for (int i = 1; i < 4; ++i) {
    const TrackingResult a = adam->track(fx.map, fx.raycast[size_t(i)], fx.truth[0], *raster, adam_config);
    const TrackingResult g = gn->track(fx.map, fx.raycast[size_t(i)], fx.truth[0], *raster, gn_config);
    std::printf("[gn] frame %d from frame 0's pose: adam loss %.2f, %d renders; align + gn loss %.2f, %d renders\n",
                i, a.final_loss, a.renders, g.final_loss, g.renders);
    EXPECT_FALSE(g.failed) << g.failure;
    EXPECT_LE(g.final_loss, 1.01 * a.final_loss) << "frame " << i;
    EXPECT_LE(5 * g.renders, a.renders + 4) << "frame " << i;
  }
}
