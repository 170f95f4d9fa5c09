// The readers on the real sample data in ../shared/data (skipped when it is absent).
#include <gtest/gtest.h>
#include <hierslam/dataset.h>

#include <algorithm>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

// Fraction of pixels with depth, and whether all of them lie in [lo, hi] metres.
std::pair<double, bool> depth_summary(const ImageF& depth, float lo, float hi) {
  size_t valid = 0;
  bool in_range = true;
  for (float d : depth.data) {
    if (d == 0) continue;
    ++valid;
    in_range &= d >= lo && d <= hi;
  }
  return {static_cast<double>(valid) / depth.data.size(), in_range};
}

bool colours_in_unit_range(const ImageF& color) {
  return std::all_of(color.data.begin(), color.data.end(), [](float c) { return c >= 0 && c <= 1; });
}

}  // namespace

TEST(SharedSamples, ReplicaOffice0) {
  HIERSLAM_REQUIRE_SHARED_DATA(data);
  const auto ds = open_dataset("replica", data + "/replica_office0_sample", "office0");
  EXPECT_EQ(ds->size(), 4u) << "4 images, although traj.txt holds 2000 poses";
  const Intrinsics k = ds->intrinsics();
  EXPECT_EQ(k.width, 1200);
  EXPECT_EQ(k.height, 680);
  EXPECT_DOUBLE_EQ(k.fx, 600);
  EXPECT_DOUBLE_EQ(k.fy, 600);
  EXPECT_DOUBLE_EQ(k.cx, 599.5);
  EXPECT_DOUBLE_EQ(k.cy, 339.5);
  EXPECT_FALSE(ds->has_labels());

  const Frame f = ds->load(0);
  ASSERT_EQ(f.depth.width, 1200);
  ASSERT_EQ(f.color.height, 680);
  EXPECT_TRUE(colours_in_unit_range(f.color));
  const auto [valid, in_range] = depth_summary(f.depth, 0.05f, 10.f);  // an office: metres
  EXPECT_GT(valid, 0.9);
  EXPECT_TRUE(in_range);
  ASSERT_TRUE(f.gt_camera_to_world.has_value());
  // The first line of traj.txt.
  EXPECT_NEAR((*f.gt_camera_to_world)(0, 0), 9.062491181555123454e-01, 1e-15);
  EXPECT_NEAR((*f.gt_camera_to_world)(0, 3), -3.569159214564542326e-01, 1e-15);
  EXPECT_NEAR((*f.gt_camera_to_world)(2, 3), 8.192365926179191460e-01, 1e-15);

  DatasetOptions half;
  half.downscale = 0.5;
  const Frame small = open_dataset("replica", data + "/replica_office0_sample", "office0", half)->load(3);
  EXPECT_EQ(small.color.width, 600);
  EXPECT_EQ(small.depth.height, 340);
  EXPECT_DOUBLE_EQ(small.intrinsics.fx, 300);
}

TEST(SharedSamples, IclLivingRoom) {
  HIERSLAM_REQUIRE_SHARED_DATA(data);
  const auto ds = open_dataset("icl", data, "icl_nuim_livingroom1");
  ASSERT_EQ(ds->size(), 211u);
  const Intrinsics k = ds->intrinsics();
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 525);
  EXPECT_DOUBLE_EQ(k.cy, 239.5);

  const Frame first = ds->load(0);
  EXPECT_TRUE(colours_in_unit_range(first.color));
  const auto [valid, in_range] = depth_summary(first.depth, 0.1f, 15.f);
  EXPECT_GT(valid, 0.5);
  EXPECT_TRUE(in_range);
  ASSERT_TRUE(first.gt_camera_to_world.has_value());
  EXPECT_LT((*first.gt_camera_to_world - Mat4::Identity()).norm(), 1e-7);  // the log starts at I

  const Frame second = ds->load(1);
  ASSERT_TRUE(second.gt_camera_to_world.has_value());
  EXPECT_NEAR((*second.gt_camera_to_world)(0, 3), 0.00118646, 1e-9);
  EXPECT_NEAR((*second.gt_camera_to_world)(1, 3), -0.02351636, 1e-9);

  const Frame last = ds->load(210);
  ASSERT_TRUE(last.gt_camera_to_world.has_value());
  EXPECT_NEAR((*last.gt_camera_to_world)(0, 3), 0.94759931, 1e-9);
}

TEST(SharedSamples, Open3dSingleFramesPreferTrajectoryLog) {
  HIERSLAM_REQUIRE_SHARED_DATA(data);
  // color/ instead of image/, and trajectory.log beside odometry.log.
  const auto ds = open_dataset("icl", data, "rgbd_single_frames");
  ASSERT_EQ(ds->size(), 5u);
  const Frame f = ds->load(0);
  ASSERT_TRUE(f.gt_camera_to_world.has_value());
  EXPECT_NEAR((*f.gt_camera_to_world)(0, 0), -0.2739592186924325, 1e-15);
  EXPECT_NEAR((*f.gt_camera_to_world)(2, 3), 2.1264800183565487, 1e-15);
}

TEST(SharedSamples, TumFrameThroughAFileList) {
  HIERSLAM_REQUIRE_SHARED_DATA(data);
  // A one-frame TUM sequence whose lists point at the real TUM frame (absolute paths).
  const fs::path root = scratch_dir("shared-tum");
  const std::string frames = data + "/rgbd_single_frames/other_formats/";
  write_text(root / "rgbd_dataset_freiburg1_one" / "rgb.txt", "1.0 " + frames + "TUM_color.png\n");
  write_text(root / "rgbd_dataset_freiburg1_one" / "depth.txt", "1.01 " + frames + "TUM_depth.png\n");
  const auto ds = open_dataset("tum", root.string(), "rgbd_dataset_freiburg1_one");
  ASSERT_EQ(ds->size(), 1u);
  const Frame f = ds->load(0);
  EXPECT_DOUBLE_EQ(f.timestamp, 1.0);
  EXPECT_FALSE(f.gt_camera_to_world.has_value());
  EXPECT_TRUE(colours_in_unit_range(f.color));
  const auto [valid, in_range] = depth_summary(f.depth, 0.2f, 10.f);  // scale 5000
  EXPECT_GT(valid, 0.3);
  EXPECT_TRUE(in_range);
}

TEST(SharedSamples, TumTrajectories) {
  HIERSLAM_REQUIRE_SHARED_DATA(data);
  const fs::path dir = fs::path(data) / "tum_trajectories";
  struct Case {
    const char* file;
    size_t poses;
  } cases[] = {{"fr2_desk_ORB.txt", 2893},
               {"fr2_desk_ORB_kf_mono.txt", 157},
               {"fr2_desk_groundtruth.txt", 20957},
               {"freiburg1_xyz-ORB_kf_mono.txt", 32},
               {"freiburg1_xyz-groundtruth.txt", 3000},
               {"freiburg1_xyz-rgbdslam.txt", 788},
               {"freiburg1_xyz-rgbdslam_drift.txt", 788}};
  const fs::path out = scratch_dir("shared-tum-traj");
  for (const Case& c : cases) {
    const std::vector<StampedPose> poses = read_tum_trajectory((dir / c.file).string());
    EXPECT_EQ(poses.size(), c.poses) << c.file;
    for (const StampedPose& p : poses) ASSERT_TRUE(is_valid_rigid(p.camera_to_world, 1e-9)) << c.file;
    // Written and read back: same timestamps, poses to the written precision.
    write_tum_trajectory((out / c.file).string(), poses);
    const std::vector<StampedPose> back = read_tum_trajectory((out / c.file).string());
    ASSERT_EQ(back.size(), poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      ASSERT_EQ(back[i].timestamp, poses[i].timestamp) << c.file << " " << i;
      ASSERT_LT((back[i].camera_to_world - poses[i].camera_to_world).cwiseAbs().maxCoeff(), 1e-7);
    }
  }
  // The first ground-truth pose of fr1/xyz.
  const auto gt = read_tum_trajectory((dir / "freiburg1_xyz-groundtruth.txt").string());
  EXPECT_DOUBLE_EQ(gt[0].timestamp, 1305031098.6659);
}
