// The Replica reader on a generated NICE-SLAM-layout sequence.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>

#include <cmath>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

// Depth in metres the fixture wrote at stored pixel (x, y) of frame i (cam_params scale 1000).
float fixture_depth(int x, int y, int i) { return (kDepthBase + 100 * x + y + i) / 1000.f; }

}  // namespace

TEST(Replica, ReadsFramesAsWritten) {
  const fs::path root = scratch_dir("replica-basic");
  make_replica(root, "room", 3);
  const auto ds = open_dataset("replica", root.string(), "room");
  EXPECT_EQ(ds->kind(), "replica");
  EXPECT_EQ(ds->path(), (root / "room").string());
  ASSERT_EQ(ds->size(), 3u);  // the images, not the 5 poses of traj.txt

  const Intrinsics k = ds->intrinsics();
  EXPECT_EQ(k.width, 16);
  EXPECT_EQ(k.height, 12);
  EXPECT_DOUBLE_EQ(k.fx, 20);
  EXPECT_DOUBLE_EQ(k.fy, 21);
  EXPECT_DOUBLE_EQ(k.cx, 7.5);
  EXPECT_DOUBLE_EQ(k.cy, 5.5);

  EXPECT_TRUE(ds->has_labels());
  const auto classes = ds->classes();
  ASSERT_EQ(classes.size(), 8u);  // void + 7
  EXPECT_EQ(classes[0].id, 0);
  EXPECT_EQ(classes[3].name, "chair");

  for (int i = 0; i < 3; ++i) {
    const Frame f = ds->load(i);
    EXPECT_EQ(f.index, i);
    EXPECT_DOUBLE_EQ(f.timestamp, i);
    ASSERT_EQ(f.color.width, 16);
    ASSERT_EQ(f.color.height, 12);
    ASSERT_EQ(f.color.channels, 3);
    // RGB order: the fixture's colour is (200, 40 + 10 i, 10).
    const cv::Vec3b rgb = frame_rgb(i);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(f.color.at(5, 7, c), rgb[c] / 255.f, 3 / 255.f) << c;
    // Depth scale from cam_params.json.
    EXPECT_FLOAT_EQ(f.depth.at(3, 2), fixture_depth(3, 2, i));
    EXPECT_FLOAT_EQ(f.depth.at(15, 11), fixture_depth(15, 11, i));
    ASSERT_EQ(f.labels.width, 16);
    EXPECT_EQ(f.labels.at(0, 0), 1 + i);
    EXPECT_EQ(f.labels.at(13, 4), 1 + 3 + i);
    ASSERT_TRUE(f.gt_camera_to_world.has_value());
    EXPECT_LT((*f.gt_camera_to_world - test_pose(i)).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(f.intrinsics.fx, 20);
  }
}

TEST(Replica, CropThenDownscale) {
  const fs::path root = scratch_dir("replica-crop");
  make_replica(root, "room", 2);
  DatasetOptions options;
  options.crop_edge = 2;    // 16x12 -> 12x8
  options.downscale = 0.5;  // -> 6x4
  const auto ds = open_dataset("replica", root.string(), "room", options);
  const Intrinsics k = ds->intrinsics();
  EXPECT_EQ(k.width, 6);
  EXPECT_EQ(k.height, 4);
  EXPECT_DOUBLE_EQ(k.fx, 10);
  EXPECT_DOUBLE_EQ(k.fy, 10.5);
  // Crop moves the centre by 2 pixels, then scaling keeps pixel centres: (c + 0.5) / 2 - 0.5.
  EXPECT_DOUBLE_EQ(k.cx, (7.5 - 2 + 0.5) * 0.5 - 0.5);
  EXPECT_DOUBLE_EQ(k.cy, (5.5 - 2 + 0.5) * 0.5 - 0.5);

  const Frame f = ds->load(1);
  ASSERT_EQ(f.color.width, 6);
  ASSERT_EQ(f.color.height, 4);
  ASSERT_EQ(f.depth.width, 6);
  ASSERT_EQ(f.labels.height, 4);
  EXPECT_EQ(f.intrinsics.width, 6);
  // Nearest neighbour: every depth is one of the stored pixels of its 2x2 block, shifted by the
  // crop, never a blend of them.
  for (int v = 0; v < 4; ++v)
    for (int u = 0; u < 6; ++u) {
      bool found = false;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx)
          found |= std::abs(f.depth.at(u, v) - fixture_depth(2 + 2 * u + dx, 2 + 2 * v + dy, 1)) < 1e-6f;
      EXPECT_TRUE(found) << u << "," << v << ": " << f.depth.at(u, v);
      // Labels 1 + x / 4 + 1 at stored x = 2 + 2u (+0 or 1).
      const int x0 = 2 + 2 * u;
      EXPECT_TRUE(f.labels.at(u, v) == 2 + x0 / 4 || f.labels.at(u, v) == 2 + (x0 + 1) / 4);
    }
  const cv::Vec3b rgb = frame_rgb(1);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(f.color.at(2, 2, c), rgb[c] / 255.f, 3 / 255.f);
}

TEST(Replica, StrideAndMaxFrames) {
  const fs::path root = scratch_dir("replica-stride");
  make_replica(root, "room", 5, /*labels=*/false);
  DatasetOptions options;
  options.stride = 2;  // frames 0, 2, 4
  options.max_frames = 2;
  const auto ds = open_dataset("replica", root.string(), "room", options);
  ASSERT_EQ(ds->size(), 2u);
  EXPECT_FALSE(ds->has_labels());
  EXPECT_TRUE(ds->classes().empty());
  const Frame f = ds->load(1);  // stored frame 2
  EXPECT_EQ(f.index, 1);
  EXPECT_TRUE(f.labels.empty());
  EXPECT_FLOAT_EQ(f.depth.at(0, 0), fixture_depth(0, 0, 2));
  EXPECT_LT((*f.gt_camera_to_world - test_pose(2)).norm(), 1e-12);
}

TEST(Replica, LabelsCanBeSkipped) {
  const fs::path root = scratch_dir("replica-nolabels");
  make_replica(root, "room", 1);
  DatasetOptions options;
  options.load_labels = false;
  const auto ds = open_dataset("replica", root.string(), "room", options);
  EXPECT_FALSE(ds->has_labels());
  EXPECT_FALSE(ds->classes().empty());  // the class list is still the dataset's
  EXPECT_TRUE(ds->load(0).labels.empty());
}

TEST(Replica, SixteenBitLabels) {
  const fs::path root = scratch_dir("replica-labels16");
  make_replica(root, "room", 1);
  write_labels(root / "room" / "semantic_class" / "semantic_class_0.png", kReplicaW, kReplicaH, 300, CV_16UC1);
  const Frame f = open_dataset("replica", root.string(), "room")->load(0);
  EXPECT_EQ(f.labels.at(0, 0), 301);
  EXPECT_EQ(f.labels.at(15, 0), 304);
}

TEST(Replica, CamParamsInDataRootAndDefaults) {
  const fs::path root = scratch_dir("replica-camparams");
  make_replica(root, "room", 1, true, /*cam_params=*/false);
  // No cam_params.json anywhere: NICE-SLAM's Replica camera.
  Intrinsics k = open_dataset("replica", root.string(), "room")->intrinsics();
  EXPECT_EQ(k.width, 1200);
  EXPECT_EQ(k.height, 680);
  EXPECT_DOUBLE_EQ(k.fx, 600);
  EXPECT_DOUBLE_EQ(k.cx, 599.5);
  EXPECT_DOUBLE_EQ(k.cy, 339.5);
  // In the data root, as the shared office0 sample has it.
  write_text(root / "cam_params.json", replica_cam_params());
  const auto ds = open_dataset("replica", root.string(), "room");
  EXPECT_EQ(ds->intrinsics().width, 16);
  EXPECT_FLOAT_EQ(ds->load(0).depth.at(1, 1), fixture_depth(1, 1, 0));
}

TEST(Replica, InfPoseIsAbsent) {
  const fs::path root = scratch_dir("replica-inf");
  make_replica(root, "room", 2, false);
  Mat4 lost = Mat4::Constant(-std::numeric_limits<double>::infinity());
  write_text(root / "room" / "traj.txt", row_major_line(test_pose(0)) + row_major_line(lost));
  const auto ds = open_dataset("replica", root.string(), "room");
  EXPECT_TRUE(ds->load(0).gt_camera_to_world.has_value());
  EXPECT_FALSE(ds->load(1).gt_camera_to_world.has_value());
}
