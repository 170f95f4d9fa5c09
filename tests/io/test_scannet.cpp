// The ScanNet reader on a generated scene: colour at twice the depth resolution, numbered
// 0, 1, 2, 10 (numeric order, not lexicographic), one lost (inf) pose, raw-id labels.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

constexpr int kDepthW = 16, kDepthH = 12;
const int kFrameNumbers[] = {0, 1, 2, 10};

// Raw ScanNet ids: 1001 on the left half of the colour image, 2002 on the right.
void write_raw_labels(const fs::path& path, int w, int h) {
  fs::create_directories(path.parent_path());
  cv::Mat labels(h, w, CV_16UC1, cv::Scalar(1001));
  labels(cv::Rect(w / 2, 0, w / 2, h)).setTo(2002);
  cv::imwrite(path.string(), labels);
}

void make_scannet(const fs::path& root, const std::string& scene) {
  const fs::path dir = root / scene;
  for (int n : kFrameNumbers) {
    const std::string s = std::to_string(n);
    write_color(dir / "color" / (s + ".jpg"), 2 * kDepthW, 2 * kDepthH, frame_rgb(n));
    write_depth(dir / "depth" / (s + ".png"), kDepthW, kDepthH, n);
    write_raw_labels(dir / "label-filt" / (s + ".png"), 2 * kDepthW, 2 * kDepthH);
    std::string pose = matrix_rows(test_pose(n));
    if (n == 1) pose = "-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n";
    write_text(dir / "pose" / (s + ".txt"), pose);
  }
  Mat4 K = Mat4::Identity();
  K(0, 0) = 14.5, K(1, 1) = 15.5, K(0, 2) = 7.25, K(1, 2) = 5.75;
  write_text(dir / "intrinsic" / "intrinsic_depth.txt", matrix_rows(K));
  write_text(root / "scannetv2-labels.combined.tsv",
             "id\traw_category\tcategory\tcount\tnyu40id\n"
             "1001\tchair\tchair\t10\t5\n"
             "2002\ttable\ttable\t8\t7\n"
             "1001\tarmchair\tchair\t2\t5\n");
}

}  // namespace

TEST(ScanNet, ReadsScene) {
  const fs::path root = scratch_dir("scannet-basic");
  make_scannet(root, "scene0000_00");
  const auto ds = open_dataset("scannet", root.string(), "scene0000_00");
  ASSERT_EQ(ds->size(), 4u);
  const Intrinsics k = ds->intrinsics();  // the depth intrinsics, at the depth resolution
  EXPECT_EQ(k.width, kDepthW);
  EXPECT_EQ(k.height, kDepthH);
  EXPECT_DOUBLE_EQ(k.fx, 14.5);
  EXPECT_DOUBLE_EQ(k.fy, 15.5);
  EXPECT_DOUBLE_EQ(k.cx, 7.25);
  EXPECT_DOUBLE_EQ(k.cy, 5.75);

  EXPECT_TRUE(ds->has_labels());
  const auto classes = ds->classes();
  ASSERT_EQ(classes.size(), 3u);  // void, 1001, 2002 (rows sharing an id are one class)
  EXPECT_EQ(classes[1].id, 1001);
  EXPECT_EQ(classes[1].name, "chair");

  for (size_t i = 0; i < 4; ++i) {
    const int n = kFrameNumbers[i];
    const Frame f = ds->load(i);
    ASSERT_EQ(f.color.width, kDepthW) << "colour is resized to the depth resolution";
    ASSERT_EQ(f.color.height, kDepthH);
    const cv::Vec3b rgb = frame_rgb(n);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(f.color.at(4, 4, c), rgb[c] / 255.f, 3 / 255.f);
    EXPECT_FLOAT_EQ(f.depth.at(5, 6), (kDepthBase + 100 * 5 + 6 + n) / 1000.f) << "millimetres";
    ASSERT_EQ(f.labels.width, kDepthW);
    EXPECT_EQ(f.labels.at(0, 3), 1001);
    EXPECT_EQ(f.labels.at(kDepthW - 1, 3), 2002);
    if (n == 1) {
      EXPECT_FALSE(f.gt_camera_to_world.has_value()) << "an inf pose is a lost one";
    } else {
      ASSERT_TRUE(f.gt_camera_to_world.has_value());
      EXPECT_LT((*f.gt_camera_to_world - test_pose(n)).norm(), 1e-12);
    }
  }
}

TEST(ScanNet, NanPoseNamesFile) {
  const fs::path root = scratch_dir("scannet-nan");
  make_scannet(root, "scene");
  const fs::path pose = root / "scene" / "pose" / "2.txt";
  write_text(pose, "1 0 0 0\n0 1 0 0\n0 0 nan 0\n0 0 0 1\n");
  const auto ds = open_dataset("scannet", root.string(), "scene");
  try {
    ds->load(2);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(pose.string() + ":3"), std::string::npos) << e.what();
  }
}

TEST(ScanNet, MissingIntrinsicsNamesFile) {
  const fs::path root = scratch_dir("scannet-nointrinsics");
  make_scannet(root, "scene");
  fs::remove(root / "scene" / "intrinsic" / "intrinsic_depth.txt");
  try {
    open_dataset("scannet", root.string(), "scene");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsic_depth.txt"), std::string::npos) << e.what();
  }
}
