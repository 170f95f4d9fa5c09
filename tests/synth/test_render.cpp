#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <omp.h>

#include <hierslam/error.h>
#include <hierslam/synth.h>

#include "synth/scene.h"
#include "synth_test_util.h"

using namespace hierslam;
using hierslam::testing::back_project;

namespace {

SynthOptions options(int w, int h, uint64_t seed = 1) {
  SynthOptions o;
  o.width = w;
  o.height = h;
  o.seed = seed;
  return o;
}

/// The pose at the room's centre, 1.5 m up, looking along +x (camera right = world -y,
/// camera down = world -z).
Mat4 centre_pose_looking_along_x(const synth::Room& r) {
  Mat4 T = Mat4::Identity();
  T.block<3, 1>(0, 0) = Eigen::Vector3d(0, -1, 0);
  T.block<3, 1>(0, 1) = Eigen::Vector3d(0, 0, -1);
  T.block<3, 1>(0, 2) = Eigen::Vector3d(1, 0, 0);
  T.block<3, 1>(0, 3) = Eigen::Vector3d(r.size_x / 2, r.size_y / 2, 1.5);
  return T;
}

}  // namespace

TEST(SynthRender, ReplicaLikeIntrinsics) {
  const SynthScene replica(options(1200, 680));
  const Intrinsics k = replica.intrinsics();
  EXPECT_EQ(k.width, 1200);
  EXPECT_EQ(k.height, 680);
  EXPECT_DOUBLE_EQ(k.fx, 600);
  EXPECT_DOUBLE_EQ(k.fy, 600);
  EXPECT_DOUBLE_EQ(k.cx, 599.5);
  EXPECT_DOUBLE_EQ(k.cy, 339.5);
}

TEST(SynthRender, BadSizesAreRejected) {
  EXPECT_THROW(SynthScene(options(0, 240)), Error);
  EXPECT_THROW(SynthScene(options(320, -5)), Error);
  SynthOptions no_frames = options(32, 24);
  no_frames.frames = 0;
  EXPECT_THROW(SynthScene{no_frames}, Error);
}

// Every pixel back-projected with its depth lies on a surface of the class its label names,
// and inside no primitive at all.
TEST(SynthRender, DepthAndLabelsAgreeWithTheGeometry) {
  const SynthScene scene(options(80, 60, 3));
  const synth::SceneLayout layout = synth::build_scene(scene.classes(), 3);
  const Intrinsics k = scene.intrinsics();
  for (const int frame : {0, 37, 400}) {
    const SynthView view = scene.render(frame);
    int checked = 0;
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) {
        const double depth = view.depth.at(u, v);
        const int label = view.labels.at(u, v);
        ASSERT_GT(depth, 0) << "no hit at " << u << "," << v;  // a closed room
        ASSERT_NE(label, 0);
        const Eigen::Vector3d p = back_project(k, view.camera_to_world, u, v, depth);
        double on_label = std::numeric_limits<double>::infinity(), deepest = 0;
        for (const auto& prim : layout.primitives) {
          const double d = synth::signed_distance(prim, p);
          if (prim.class_id == label) on_label = std::min(on_label, std::abs(d));
          deepest = std::min(deepest, d);
        }
        EXPECT_LT(on_label, 2e-3) << "frame " << frame << " pixel " << u << "," << v;
        EXPECT_GT(deepest, -2e-3) << "frame " << frame << " pixel " << u << "," << v;
        ++checked;
      }
    EXPECT_EQ(checked, k.width * k.height);
  }
}

// From the room's centre looking along +x, the depth of every wall, floor and ceiling pixel is
// the analytic distance along the camera axis to the nearest room plane the ray meets.
TEST(SynthRender, RoomSurfaceDepthIsTheAnalyticDistance) {
  const SynthScene scene(options(80, 60, 2));
  const synth::SceneLayout layout = synth::build_scene(scene.classes(), 2);
  const synth::Room& r = layout.room;
  const int wall = hierslam::testing::class_id_named(scene.classes(), "wall");
  const int floor = hierslam::testing::class_id_named(scene.classes(), "floor");
  const int ceiling = hierslam::testing::class_id_named(scene.classes(), "ceiling");
  const Mat4 pose = centre_pose_looking_along_x(r);
  const SynthView view = scene.render_pose(pose);
  const Intrinsics k = scene.intrinsics();
  const Eigen::Vector3d c = pose.block<3, 1>(0, 3);
  int room_pixels = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const int label = view.labels.at(u, v);
      if (label != wall && label != floor && label != ceiling) continue;
      // Ray with camera z = 1: world direction d; distance to plane axis[i] = value is
      // (value - c[i]) / d[i] when positive.
      const Eigen::Vector3d d = pose.block<3, 3>(0, 0) * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1);
      const auto plane = [&](int axis, double value) {
        const double t = (value - c[axis]) / d[axis];
        return t > 0 ? t : std::numeric_limits<double>::infinity();
      };
      double expected;
      if (label == wall)
        expected = std::min({plane(0, 0), plane(0, r.size_x), plane(1, 0), plane(1, r.size_y)});
      else
        expected = plane(2, label == floor ? 0 : r.height);
      EXPECT_NEAR(view.depth.at(u, v), expected, 1e-5 * expected) << u << "," << v;
      ++room_pixels;
    }
  EXPECT_GT(room_pixels, k.width * k.height / 5);
}

TEST(SynthRender, EverySurfaceIsTextured) {
  const SynthScene scene(options(160, 120, 4));
  for (const int frame : {0, 250}) {
    const SynthView view = scene.render(frame);
    std::map<int, std::vector<float>> greys;  // per label
    for (int v = 0; v < view.depth.height; ++v)
      for (int u = 0; u < view.depth.width; ++u)
        greys[view.labels.at(u, v)].push_back(view.color.at(u, v, 0) + view.color.at(u, v, 1) +
                                              view.color.at(u, v, 2));
    for (const auto& [label, g] : greys) {
      for (const float x : g) ASSERT_TRUE(x >= 0 && x <= 3);
      if (g.size() < 150) continue;
      double mean = 0, var = 0;
      for (const float x : g) mean += x / g.size();
      for (const float x : g) var += (x - mean) * (x - mean) / g.size();
      EXPECT_GT(std::sqrt(var), 0.01) << "label " << label << " is flat in frame " << frame;
    }
  }
}

TEST(SynthRender, SameImageWhateverTheThreadCount) {
  const SynthScene scene(options(64, 48, 5));
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const SynthView one = scene.render(12);
  omp_set_num_threads(std::max(2, threads));
  const SynthView many = scene.render(12);
  omp_set_num_threads(threads);
  EXPECT_EQ(one.color.data, many.color.data);
  EXPECT_EQ(one.depth.data, many.depth.data);
  EXPECT_EQ(one.labels.data, many.labels.data);
}

TEST(SynthRender, FrameIsTheRenderAsADatasetFrame) {
  const SynthScene scene(options(48, 36, 2));
  const SynthView v = scene.render(3);
  const Frame f = scene.frame(3);
  EXPECT_EQ(f.index, 3);
  EXPECT_EQ(f.timestamp, 3.0);
  EXPECT_EQ(f.color.data, v.color.data);
  EXPECT_EQ(f.depth.data, v.depth.data);
  EXPECT_EQ(f.labels.data, v.labels.data);
  ASSERT_TRUE(f.gt_camera_to_world.has_value());
  EXPECT_EQ(*f.gt_camera_to_world, v.camera_to_world);
  EXPECT_EQ(f.intrinsics.width, 48);
  EXPECT_EQ(f.intrinsics.fx, scene.intrinsics().fx);
}
