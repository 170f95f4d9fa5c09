// The TUM RGB-D reader: timestamp association of rgb, depth and ground truth.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

constexpr int kW = 8, kH = 6;

// rgb at 1.00, 1.10, 1.20, 1.30; depth at 1.005, 1.108, 1.25, 1.31 (depth k holds k + 1 metres).
// 1.20 has no depth within 0.02 s and is dropped. Ground truth at 1.00, 1.14, 1.29: frame 1.10
// has none within 0.02 s.
void make_tum(const fs::path& root, const std::string& seq, bool cam_params) {
  const fs::path dir = root / seq;
  const double rgb_t[] = {1.00, 1.10, 1.20, 1.30};
  const char* depth_t[] = {"1.005", "1.108", "1.25", "1.31"};
  std::string rgb_txt = "# color images\n# timestamp filename\n";
  std::string depth_txt = "# depth maps\n";
  for (int k = 0; k < 4; ++k) {
    const std::string name = std::to_string(k) + ".png";
    write_color(dir / "rgb" / name, kW, kH, frame_rgb(k));
    write_flat_depth(dir / "depth" / name, kW, kH, static_cast<uint16_t>(5000 * (k + 1)));
    char line[64];
    std::snprintf(line, sizeof line, "%.2f rgb/%s\n", rgb_t[k], name.c_str());
    rgb_txt += line;
    depth_txt += std::string(depth_t[k]) + " depth/" + name + "\n";
  }
  write_text(dir / "rgb.txt", rgb_txt);
  write_text(dir / "depth.txt", depth_txt);
  write_text(dir / "groundtruth.txt",
             "# timestamp tx ty tz qx qy qz qw\n"
             "1.00 1 2 3 0 0 0 1\n"
             "1.14 4 5 6 0 0 0 1\n"
             "1.29 7 8 9 0 0 0.70710678 0.70710678\n");
  if (cam_params)
    write_text(dir / "cam_params.json",
               R"({"camera": {"w": 8, "h": 6, "fx": 9, "fy": 9.5, "cx": 3.5, "cy": 2.5}})");
}

}  // namespace

TEST(Tum, AssociatesByTimestamp) {
  const fs::path root = scratch_dir("tum-assoc");
  make_tum(root, "rgbd_dataset_freiburg1_test", /*cam_params=*/true);
  const auto ds = open_dataset("tum", root.string(), "rgbd_dataset_freiburg1_test");
  ASSERT_EQ(ds->size(), 3u) << "the frame at 1.20 has no depth partner";
  EXPECT_FALSE(ds->has_labels());
  EXPECT_EQ(ds->intrinsics().width, 8);
  EXPECT_DOUBLE_EQ(ds->intrinsics().fy, 9.5);

  const double expected_t[] = {1.00, 1.10, 1.30};
  const float expected_depth[] = {1, 2, 4};  // depth images 0, 1 and 3, at scale 5000
  const int expected_rgb[] = {0, 1, 3};
  for (int i = 0; i < 3; ++i) {
    const Frame f = ds->load(i);
    EXPECT_DOUBLE_EQ(f.timestamp, expected_t[i]);
    EXPECT_FLOAT_EQ(f.depth.at(2, 2), expected_depth[i]);
    EXPECT_NEAR(f.color.at(1, 1, 1), frame_rgb(expected_rgb[i])[1] / 255.f, 3 / 255.f);
  }
  const Frame f0 = ds->load(0), f1 = ds->load(1), f2 = ds->load(2);
  ASSERT_TRUE(f0.gt_camera_to_world.has_value());
  EXPECT_LT((f0.gt_camera_to_world->topRightCorner<3, 1>() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_FALSE(f1.gt_camera_to_world.has_value()) << "nearest ground truth is 0.04 s away";
  ASSERT_TRUE(f2.gt_camera_to_world.has_value());
  // qz = qw = 1/sqrt(2): 90 degrees about z.
  EXPECT_NEAR((*f2.gt_camera_to_world)(0, 1), -1, 1e-7);
  EXPECT_NEAR((*f2.gt_camera_to_world)(1, 0), 1, 1e-7);
}

TEST(Tum, IntrinsicsFromSequenceName) {
  const fs::path root = scratch_dir("tum-names");
  struct Case {
    const char* seq;
    double fx, fy, cx, cy;
  } cases[] = {{"rgbd_dataset_freiburg1_xyz", 517.3, 516.5, 318.6, 255.3},
               {"rgbd_dataset_freiburg2_desk", 520.9, 521.0, 325.1, 249.7},
               {"rgbd_dataset_freiburg3_office", 535.4, 539.2, 320.1, 247.6}};
  for (const Case& c : cases) {
    make_tum(root, c.seq, /*cam_params=*/false);
    const Intrinsics k = open_dataset("tum", root.string(), c.seq)->intrinsics();
    EXPECT_EQ(k.width, 640) << c.seq;
    EXPECT_EQ(k.height, 480) << c.seq;
    EXPECT_DOUBLE_EQ(k.fx, c.fx) << c.seq;
    EXPECT_DOUBLE_EQ(k.fy, c.fy) << c.seq;
    EXPECT_DOUBLE_EQ(k.cx, c.cx) << c.seq;
    EXPECT_DOUBLE_EQ(k.cy, c.cy) << c.seq;
  }
  make_tum(root, "my_own_camera", false);
  EXPECT_THROW(open_dataset("tum", root.string(), "my_own_camera"), Error);
}

TEST(Tum, BadGroundTruthLineNamesFileAndLine) {
  const fs::path root = scratch_dir("tum-badgt");
  make_tum(root, "rgbd_dataset_freiburg1_x", true);
  const fs::path gt = root / "rgbd_dataset_freiburg1_x" / "groundtruth.txt";
  write_text(gt, "# header\n1.00 1 2 3 0 0 0 1\n1.10 1 2 3 0 0 1\n");
  try {
    open_dataset("tum", root.string(), "rgbd_dataset_freiburg1_x");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(gt.string() + ":3"), std::string::npos) << e.what();
  }
}

TEST(Tum, MissingRgbFileNamesIt) {
  const fs::path root = scratch_dir("tum-missing");
  make_tum(root, "rgbd_dataset_freiburg1_x", true);
  fs::remove(root / "rgbd_dataset_freiburg1_x" / "rgb" / "3.png");
  const auto ds = open_dataset("tum", root.string(), "rgbd_dataset_freiburg1_x");
  EXPECT_NO_THROW(ds->load(0));
  try {
    ds->load(2);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("3.png"), std::string::npos) << e.what();
  }
}
