// The ICL-NUIM (Open3D layout) reader on a generated sequence.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

constexpr int kW = 10, kH = 8;

std::string open3d_log(int poses, int pose_offset) {
  std::string log;
  for (int i = 0; i < poses; ++i)
    log += std::to_string(i) + " " + std::to_string(i) + " " + std::to_string(i + 1) + "\n" +
           matrix_rows(test_pose(i + pose_offset));
  return log;
}

void make_icl(const fs::path& root, const std::string& seq, int frames) {
  const fs::path dir = root / seq;
  char name[32];
  for (int i = 0; i < frames; ++i) {
    std::snprintf(name, sizeof name, "%05d", i);
    write_color(dir / "image" / (std::string(name) + ".jpg"), kW, kH, frame_rgb(i));
    write_depth(dir / "depth" / (std::string(name) + ".png"), kW, kH, i);
  }
  // Column-major 3x3: fx 0 0, 0 fy 0, cx cy 1.
  write_text(dir / "camera_primesense.json",
             R"({"width": 10, "height": 8, "intrinsic_matrix": [11.0, 0, 0, 0, 12.0, 0, 4.5, 3.5, 1]})");
}

}  // namespace

TEST(Icl, ReadsSequenceWithItsLog) {
  const fs::path root = scratch_dir("icl-basic");
  make_icl(root, "living", 3);
  write_text(root / "living" / "living_room.log", open3d_log(3, 0));
  const auto ds = open_dataset("icl", root.string(), "living");
  ASSERT_EQ(ds->size(), 3u);
  const Intrinsics k = ds->intrinsics();
  EXPECT_EQ(k.width, kW);
  EXPECT_EQ(k.height, kH);
  EXPECT_DOUBLE_EQ(k.fx, 11);
  EXPECT_DOUBLE_EQ(k.fy, 12);
  EXPECT_DOUBLE_EQ(k.cx, 4.5);
  EXPECT_DOUBLE_EQ(k.cy, 3.5);
  for (int i = 0; i < 3; ++i) {
    const Frame f = ds->load(i);
    EXPECT_FLOAT_EQ(f.depth.at(9, 7), (kDepthBase + 900 + 7 + i) / 1000.f) << "millimetres";
    EXPECT_NEAR(f.color.at(0, 0, 0), 200 / 255.f, 3 / 255.f);
    ASSERT_TRUE(f.gt_camera_to_world.has_value());
    EXPECT_LT((*f.gt_camera_to_world - test_pose(i)).norm(), 1e-12);
  }
}

TEST(Icl, PrefersTrajectoryLogAndToleratesNone) {
  const fs::path root = scratch_dir("icl-logs");
  make_icl(root, "living", 2);
  // No log: no ground truth, and that is fine.
  EXPECT_FALSE(open_dataset("icl", root.string(), "living")->load(0).gt_camera_to_world.has_value());

  write_text(root / "living" / "odometry.log", open3d_log(2, 5));
  write_text(root / "living" / "trajectory.log", open3d_log(2, 0));
  const Frame f = open_dataset("icl", root.string(), "living")->load(1);
  ASSERT_TRUE(f.gt_camera_to_world.has_value());
  EXPECT_LT((*f.gt_camera_to_world - test_pose(1)).norm(), 1e-12);

  // Two logs and neither is trajectory.log: ambiguous.
  fs::remove(root / "living" / "trajectory.log");
  write_text(root / "living" / "other.log", open3d_log(2, 0));
  EXPECT_THROW(open_dataset("icl", root.string(), "living"), Error);
}

TEST(Icl, DefaultIntrinsicsWithoutJson) {
  const fs::path root = scratch_dir("icl-defaults");
  make_icl(root, "living", 1);
  fs::remove(root / "living" / "camera_primesense.json");
  const Intrinsics k = open_dataset("icl", root.string(), "living")->intrinsics();
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 525);
  EXPECT_DOUBLE_EQ(k.fy, 525);
  EXPECT_DOUBLE_EQ(k.cx, 319.5);
  EXPECT_DOUBLE_EQ(k.cy, 239.5);
}

TEST(Icl, LogErrorsNameFileAndLine) {
  const fs::path root = scratch_dir("icl-badlog");
  make_icl(root, "living", 1);
  const fs::path log = root / "living" / "trajectory.log";
  write_text(log, "0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 nan\n0 0 0 1\n");
  try {
    open_dataset("icl", root.string(), "living");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(log.string() + ":4"), std::string::npos) << e.what();
  }
  // A finite matrix that is no rotation is not ground truth either.
  write_text(log, "0 0 1\n2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_THROW(open_dataset("icl", root.string(), "living"), Error);
}

TEST(Icl, CamParamsJsonGivesIntrinsicsAndDepthScale) {
  // The layout scripts/get_dataset.sh makes of the TUM-format archives: depth / 5000, the
  // intrinsics in a cam_params.json that wins over camera_primesense.json.
  const fs::path root = scratch_dir("icl-cam-params");
  make_icl(root, "living", 2);
  write_text(root / "living" / "cam_params.json",
             R"({"camera": {"w": 10, "h": 8, "fx": 21.5, "fy": 22.5, "cx": 4.25, "cy": 3.75, "scale": 5000}})");
  const auto ds = open_dataset("icl", root.string(), "living");
  const Intrinsics k = ds->intrinsics();
  EXPECT_DOUBLE_EQ(k.fx, 21.5);
  EXPECT_DOUBLE_EQ(k.fy, 22.5);
  EXPECT_DOUBLE_EQ(k.cx, 4.25);
  EXPECT_DOUBLE_EQ(k.cy, 3.75);
  EXPECT_FLOAT_EQ(ds->load(1).depth.at(9, 7), (kDepthBase + 900 + 7 + 1) / 5000.f);

  // In the data root it holds for every sequence there; without "scale" depth stays in mm.
  fs::remove(root / "living" / "cam_params.json");
  write_text(root / "cam_params.json",
             R"({"camera": {"w": 10, "h": 8, "fx": 31, "fy": 32, "cx": 4.5, "cy": 3.5}})");
  const auto from_root = open_dataset("icl", root.string(), "living");
  EXPECT_DOUBLE_EQ(from_root->intrinsics().fx, 31);
  EXPECT_FLOAT_EQ(from_root->load(0).depth.at(9, 7), (kDepthBase + 900 + 7) / 1000.f);
}
