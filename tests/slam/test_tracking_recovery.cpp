// Tracking past Gaussians beside the camera (a runaway once seen on generated seed 7, 300 frames).
//
// A Gaussian just in front of the camera's image plane but far to its side (camera-space z a
// few centimetres, |x/z| many times the field of view) is outside the view. The EWA
// linearisation J = [[fx/z, 0, -fx x/z^2], [0, fy/z, -fy y/z^2]] taken at its mean grows like
// x/z^2, so without the guard-band clamp of 3D Gaussian splatting its footprint becomes
// thousands of pixels wide and lays a faint veil at depth ~z over the whole image. In SLAM the
// camera passes such Gaussians (the walls beside it); each crosses the near plane as the pose
// moves by millimetres, the tracking loss jumps by tens of percent between neighbouring poses,
// and Adam keeps a pose centimetres off: on seed 7 the track left at frame 142 (ATE RMSE 14.9 cm;
// 0.51 cm with J clamped to the guard band, as graphdeco's rasterizer does). These tests put such
// Gaussians beside a generated scene's camera.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <hierslam/tracking.h>

#include "slam_scene.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

/// Adds Gaussians at the given camera-space points of `world_to_camera` (radius r, opaque).
void add_beside_camera(GaussianMap& map, const Mat4& world_to_camera,
                       const std::vector<Eigen::Vector3d>& camera_points, double radius) {
  const Mat4 c2w = se3_inverse(world_to_camera);
  const size_t n0 = map.size();
  map.resize(n0 + camera_points.size());
  for (size_t k = 0; k < camera_points.size(); ++k) {
    const Eigen::Vector3d pw = (c2w * camera_points[k].homogeneous()).head<3>();
    const size_t i = n0 + k;
    for (int a = 0; a < 3; ++a) {
      map.means()[3 * i + a] = float(pw[a]);
      map.colors()[3 * i + a] = 0.2f;
    }
    map.log_radii()[i] = float(std::log(radius));
    map.opacity_logits()[i] = 6.f;
  }
}

/// Points beside the camera: left, right, above, below, 6-7 cm in front of the image plane,
/// at 8-10 times the tangent of the half field of view.
std::vector<Eigen::Vector3d> beside_points() {
  return {{0.6, 0.0, 0.065}, {-0.6, 0.0, 0.07}, {0.0, 0.45, 0.065}, {0.05, -0.45, 0.07}};
}

double translation_error(const Mat4& estimate_w2c, const Mat4& truth_c2w) {
  return (estimate_w2c * truth_c2w).topRightCorner<3, 1>().norm();
}

}  // namespace

TEST(TrackingRecovery, GaussiansBesideTheCameraDoNotVeilTheView) {
  const SynthScene scene = small_scene();
  const Frame f = scene.frame(0);
  const Mat4 truth = se3_inverse(*f.gt_camera_to_world);
  const GaussianMap clean = seeded_map(scene);
  GaussianMap veiled = clean;
  add_beside_camera(veiled, truth, beside_points(), 0.03);
  auto raster = make_cpu_rasterizer();
  RasterSettings s;
  s.render_semantics = false;
  const RenderResult a = raster->forward(clean, Camera{f.intrinsics, truth}, s);
  const RenderResult b = raster->forward(veiled, Camera{f.intrinsics, truth}, s);
  size_t changed = 0;
  float worst = 0.f;
  for (size_t p = 0; p < a.depth.pixels(); ++p) {
    const float d = std::abs(a.depth.data[p] - b.depth.data[p]);
    worst = std::max(worst, d);
    if (d > 1e-3f) ++changed;
  }
  // Without the clamp about every pixel's depth moves by 10-40 cm.
  EXPECT_EQ(changed, 0u) << "of " << a.depth.pixels() << " pixels, worst " << worst << " m";
  TrackingConfig cfg;
  const TrackingLoss la = tracking_loss(a, f, cfg), lb = tracking_loss(b, f, cfg);
  EXPECT_NEAR(lb.value, la.value, 1e-3 * la.value);
}

TEST(TrackingRecovery, TracksPastGaussiansBesideTheCamera) {
  // The scene of slam.Optimizers/TrackingRecovers (its frame-0 map, a ~5 mm, ~0.2 degree bad
  // prediction), with Gaussians beside the true camera that cross the near plane (5 cm) when
  // the camera moves forward by 1.5-2 cm.
  const SynthScene scene = small_scene(240, 180);
  auto raster = make_cpu_rasterizer();
  const GaussianMap clean = mapped_first_frame(scene, *raster, 150);
  const Frame f = scene.frame(0);
  const Mat4 truth = se3_inverse(*f.gt_camera_to_world);
  GaussianMap veiled = clean;
  add_beside_camera(veiled, truth, beside_points(), 0.03);
  Vec6 xi;
  xi << 0.004, -0.0025, 0.002, 0.0025, -0.0015, 0.001;
  const Mat4 start = se3_left_update(xi, truth);
  auto tracker = make_pose_optimizer("adam");
  TrackingConfig cfg;
  const TrackingResult ra = tracker->track(clean, f, start, *raster, cfg);
  const TrackingResult rb = tracker->track(veiled, f, start, *raster, cfg);
  const double ea = translation_error(ra.world_to_camera, *f.gt_camera_to_world);
  const double eb = translation_error(rb.world_to_camera, *f.gt_camera_to_world);
  std::printf("from %.2f mm: clean map %.2f mm, with Gaussians beside the camera %.2f mm\n",
              translation_error(start, *f.gt_camera_to_world) * 1e3, ea * 1e3, eb * 1e3);
  EXPECT_FALSE(rb.failed) << rb.failure;
  EXPECT_LT(ea, 0.0015);
  EXPECT_LT(eb, 0.0015);
  EXPECT_LT(std::abs(eb - ea), 0.0002);
}
