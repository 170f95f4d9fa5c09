// Bad input: every error names the file (and line) at fault.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>

#include <functional>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

// A Replica fixture sequence for a test to break.
fs::path replica_to_break(const std::string& name, int frames = 3) {
  const fs::path root = scratch_dir(name);
  make_replica(root, "room", frames);
  return root;
}

std::unique_ptr<Dataset> open_room(const fs::path& root, const DatasetOptions& options = {}) {
  return open_dataset("replica", root.string(), "room", options);
}

}  // namespace

TEST(BadInput, MissingSequenceSaysWhereAndLayout) {
  const fs::path root = scratch_dir("bad-missing-seq");
  const std::string replica = error_of([&] { open_dataset("replica", root.string(), "office0"); });
  EXPECT_TRUE(contains(replica, (root / "office0").string())) << replica;
  EXPECT_TRUE(contains(replica, "results/frame%06d.jpg")) << replica;
  EXPECT_TRUE(contains(replica, "traj.txt")) << replica;
  EXPECT_TRUE(contains(replica, "fetch it with: scripts/get_dataset.sh replica")) << replica;
  for (const char* kind : {"scannet", "tum", "icl"}) {
    const std::string msg = error_of([&] { open_dataset(kind, root.string(), "nothing"); });
    EXPECT_TRUE(contains(msg, (root / "nothing").string())) << msg;
    EXPECT_TRUE(contains(msg, "expected")) << msg;
  }
  const std::string tum = error_of([&] { open_dataset("tum", root.string(), "rgbd_dataset_freiburg1_desk"); });
  EXPECT_TRUE(contains(tum, "fetch it with: scripts/get_dataset.sh tum rgbd_dataset_freiburg1_desk")) << tum;
  const std::string icl = error_of([&] { open_dataset("icl", root.string(), "living_room_traj0"); });
  EXPECT_TRUE(contains(icl, "fetch it with: scripts/get_dataset.sh icl living_room_traj0")) << icl;
  // ScanNet is not public: no script fetches it.
  const std::string scannet = error_of([&] { open_dataset("scannet", root.string(), "scene0000_00"); });
  EXPECT_FALSE(contains(scannet, "get_dataset.sh")) << scannet;
}

TEST(BadInput, UnknownKindListsKinds) {
  const std::string msg = error_of([] { open_dataset("kitti", "data", "00"); });
  EXPECT_TRUE(contains(msg, "kitti")) << msg;
  EXPECT_TRUE(contains(msg, "replica, scannet, tum, icl")) << msg;
}

TEST(BadInput, MissingFrameFile) {
  const fs::path root = replica_to_break("bad-missing-frame");
  fs::remove(root / "room" / "results" / "depth000001.png");
  const auto ds = open_room(root);
  EXPECT_NO_THROW(ds->load(0));
  const std::string msg = error_of([&] { ds->load(1); });
  EXPECT_TRUE(contains(msg, "depth000001.png")) << msg;
  EXPECT_TRUE(contains(msg, "missing")) << msg;
}

TEST(BadInput, TruncatedPng) {
  const fs::path root = replica_to_break("bad-truncated-png");
  cut_in_half(root / "room" / "results" / "depth000002.png");
  const std::string msg = error_of([&] { open_room(root)->load(2); });
  EXPECT_TRUE(contains(msg, "depth000002.png")) << msg;
  EXPECT_TRUE(contains(msg, "truncated")) << msg;
}

TEST(BadInput, TruncatedJpeg) {
  const fs::path root = replica_to_break("bad-truncated-jpg");
  cut_in_half(root / "room" / "results" / "frame000000.jpg");
  const std::string msg = error_of([&] { open_room(root)->load(0); });
  EXPECT_TRUE(contains(msg, "frame000000.jpg")) << msg;
  EXPECT_TRUE(contains(msg, "truncated")) << msg;
}

TEST(BadInput, CorruptImage) {
  const fs::path root = replica_to_break("bad-corrupt");
  write_text(root / "room" / "results" / "depth000000.png", "this is not a PNG");
  const std::string msg = error_of([&] { open_room(root)->load(0); });
  EXPECT_TRUE(contains(msg, "depth000000.png")) << msg;
  EXPECT_TRUE(contains(msg, "cannot decode")) << msg;
}

TEST(BadInput, DepthOfWrongSize) {
  const fs::path root = replica_to_break("bad-depth-size");
  write_depth(root / "room" / "results" / "depth000001.png", 10, 10);
  const std::string msg = error_of([&] { open_room(root)->load(1); });
  EXPECT_TRUE(contains(msg, "depth000001.png")) << msg;
  EXPECT_TRUE(contains(msg, "10x10")) << msg;
}

TEST(BadInput, ColourOfWrongSize) {
  const fs::path root = replica_to_break("bad-color-size");
  write_color(root / "room" / "results" / "frame000001.jpg", 8, 6, frame_rgb(1));
  const std::string msg = error_of([&] { open_room(root)->load(1); });
  EXPECT_TRUE(contains(msg, "frame000001.jpg")) << msg;
}

TEST(BadInput, WrongChannelsOrBitDepth) {
  const fs::path root = replica_to_break("bad-channels");
  // A grey JPEG as colour.
  cv::imwrite((root / "room" / "results" / "frame000000.jpg").string(), cv::Mat(kReplicaH, kReplicaW, CV_8UC1, cv::Scalar(9)));
  std::string msg = error_of([&] { open_room(root)->load(0); });
  EXPECT_TRUE(contains(msg, "frame000000.jpg")) << msg;
  EXPECT_TRUE(contains(msg, "3 channels")) << msg;
  // An 8-bit depth PNG.
  cv::imwrite((root / "room" / "results" / "depth000001.png").string(), cv::Mat(kReplicaH, kReplicaW, CV_8UC1, cv::Scalar(9)));
  msg = error_of([&] { open_room(root)->load(1); });
  EXPECT_TRUE(contains(msg, "depth000001.png")) << msg;
  EXPECT_TRUE(contains(msg, "16-bit")) << msg;
  // A colour PNG as labels.
  write_color(root / "room" / "semantic_class" / "semantic_class_2.png", kReplicaW, kReplicaH, frame_rgb(0));
  msg = error_of([&] { open_room(root)->load(2); });
  EXPECT_TRUE(contains(msg, "semantic_class_2.png")) << msg;
}

TEST(BadInput, NanPoseNamesFileAndLine) {
  const fs::path root = replica_to_break("bad-nan-pose");
  Mat4 broken = test_pose(1);
  broken(1, 2) = std::numeric_limits<double>::quiet_NaN();
  write_text(root / "room" / "traj.txt",
             row_major_line(test_pose(0)) + row_major_line(broken) + row_major_line(test_pose(2)));
  const std::string msg = error_of([&] { open_room(root); });
  EXPECT_TRUE(contains(msg, (root / "room" / "traj.txt").string() + ":2")) << msg;
  EXPECT_TRUE(contains(msg, "NaN")) << msg;
}

TEST(BadInput, PoseLineWithWrongCount) {
  const fs::path root = replica_to_break("bad-pose-count");
  write_text(root / "room" / "traj.txt",
             row_major_line(test_pose(0)) + "\n" + row_major_line(test_pose(1)) + "1 2 3\n");
  const std::string msg = error_of([&] { open_room(root); });
  EXPECT_TRUE(contains(msg, "traj.txt:4")) << msg;  // the blank line 2 is skipped but counted
  EXPECT_TRUE(contains(msg, "expected 16 numbers")) << msg;
}

TEST(BadInput, NotANumberInPoseFile) {
  const fs::path root = replica_to_break("bad-pose-word");
  write_text(root / "room" / "traj.txt", row_major_line(test_pose(0)) + "1 0 0 0 0 1 0 0 0 0 1 x 0 0 0 1\n");
  const std::string msg = error_of([&] { open_room(root); });
  EXPECT_TRUE(contains(msg, "traj.txt:2")) << msg;
  EXPECT_TRUE(contains(msg, "\"x\"")) << msg;
}

TEST(BadInput, FewerPosesThanImages) {
  const fs::path root = replica_to_break("bad-few-poses");
  write_text(root / "room" / "traj.txt", row_major_line(test_pose(0)));
  const std::string msg = error_of([&] { open_room(root); });
  EXPECT_TRUE(contains(msg, "traj.txt")) << msg;
}

TEST(BadInput, NonsenseOptions) {
  const fs::path root = replica_to_break("bad-options", 1);
  DatasetOptions crop;
  crop.crop_edge = 6;  // 12 rows minus 2 x 6
  EXPECT_THROW(open_room(root, crop), Error);
  DatasetOptions stride;
  stride.stride = 0;
  EXPECT_THROW(open_room(root, stride), Error);
  DatasetOptions scale;
  scale.downscale = 0;
  EXPECT_THROW(open_room(root, scale), Error);
  EXPECT_THROW(open_room(root)->load(1), Error);  // out of range
}
