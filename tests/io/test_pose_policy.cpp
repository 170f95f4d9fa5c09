// The readers' pose policy (io/pose_files.h): poses rounded in a file are projected onto the
// nearest rigid transform and counted; poses beyond the tolerance are refused with the error and
// the tolerance. What the readers return always passes the engine's own checks.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>
#include <hierslam/rasterizer.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

// A matrix printed as `format` does it ("%.7g": 7 significant digits; "%.3f": 3 decimals).
std::string rounded_line(const Mat4& m, const char* format) {
  std::string s;
  char v[64];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      std::snprintf(v, sizeof v, format, m(r, c));
      s += (s.empty() ? "" : " ") + std::string(v);
    }
  return s + "\n";
}

Mat4 parse_line(const std::string& line) {
  Mat4 m;
  std::istringstream in(line);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) in >> m(r, c);
  return m;
}

// A Replica fixture whose traj.txt holds every pose printed with `format`.
fs::path replica_with_rounded_poses(const std::string& name, const char* format, int frames = 3) {
  const fs::path root = scratch_dir(name);
  make_replica(root, "room", frames);
  std::string traj;
  for (int i = 0; i < frames + 2; ++i) traj += rounded_line(test_pose(i), format);
  write_text(root / "room" / "traj.txt", traj);
  return root;
}

}  // namespace

class RoundedPoses : public ::testing::TestWithParam<const char*> {};

TEST_P(RoundedPoses, AreProjectedCountedAndPassTheEngine) {
  const char* format = GetParam();
  std::string safe = format;
  for (char& c : safe)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  const fs::path root = replica_with_rounded_poses("pose-rounded" + safe, format);
  const auto dataset = open_dataset("replica", root.string(), "room");
  const auto raster = make_rasterizer("cpu");
  GaussianMap map(0);
  map.resize(1);
  for (size_t i = 0; i < dataset->size(); ++i) {
    const std::optional<Mat4> gt = dataset->ground_truth(i);
    ASSERT_TRUE(gt);
    EXPECT_LT(rigid_error(*gt), 1e-12) << format << " frame " << i;
    // Projection moves a pose by about its rounding, no more.
    const Mat4 stored = parse_line(rounded_line(test_pose(int(i)), format));
    EXPECT_LT((*gt - stored).cwiseAbs().maxCoeff(), 5 * rigid_error(stored) + 1e-12) << format;
    // The rasterizer's own check (1e-4) accepts what the reader returned: the bug of a
    // benchmark whose 7-digit poses were read, then refused when frame 0 seeded the map.
    EXPECT_NO_THROW(raster->forward(map, Camera{dataset->intrinsics(), se3_inverse(*gt)}, RasterSettings{}))
        << format;
  }
  // The log counts the poses that were off by more than rounding in the last digit (1e-6):
  // none of the 7-digit ones, every one printed with 4 or 3 decimals.
  size_t off = 0;
  for (int i = 0; i < int(dataset->size()) + 2; ++i)
    off += rigid_error(parse_line(rounded_line(test_pose(i), format))) > 1e-6;
  const std::vector<std::string> notes = dataset->notes();
  if (std::string(format) == "%.7g") {
    EXPECT_EQ(off, 0u);
    EXPECT_TRUE(notes.empty());
    return;
  }
  EXPECT_EQ(off, 5u) << format;
  ASSERT_EQ(notes.size(), 1u) << format;
  EXPECT_TRUE(contains(notes[0], "5 of 5 poses")) << notes[0];
  EXPECT_TRUE(contains(notes[0], "tolerance 0.005")) << notes[0];
  EXPECT_TRUE(contains(notes[0], "traj.txt")) << notes[0];
}

// 7 significant digits (the benchmark of the bug report), 4 and 3 decimals.
INSTANTIATE_TEST_SUITE_P(Formats, RoundedPoses, ::testing::Values("%.7g", "%.4f", "%.3f"));

TEST(PosePolicy, ExactPosesAreNotCounted) {
  const fs::path root = scratch_dir("pose-exact");
  make_replica(root, "room", 3);  // printed with 17 digits
  EXPECT_TRUE(open_dataset("replica", root.string(), "room")->notes().empty());
}

TEST(PosePolicy, BeyondTheToleranceIsRefusedWithErrorAndTolerance) {
  // Two decimals are no longer a rotation rounded: |R^T R - I| reaches ~1e-2.
  const fs::path two = replica_with_rounded_poses("pose-two-decimals", "%.2f");
  std::string msg = error_of([&] { open_dataset("replica", two.string(), "room"); });
  EXPECT_TRUE(contains(msg, "traj.txt:")) << msg;
  EXPECT_TRUE(contains(msg, "not a rigid transform")) << msg;
  EXPECT_TRUE(contains(msg, "tolerance 0.005")) << msg;

  // A scaled rotation, a reflection and a bad last row.
  const auto refused = [&](const Mat4& m, const std::string& name, const std::string& error_text) {
    const fs::path root = scratch_dir(name);
    make_replica(root, "room", 2);
    write_text(root / "room" / "traj.txt", row_major_line(test_pose(0)) + row_major_line(m));
    const std::string e = error_of([&] { open_dataset("replica", root.string(), "room"); });
    EXPECT_TRUE(contains(e, "traj.txt:2")) << e;
    EXPECT_TRUE(contains(e, "is " + error_text)) << e;
  };
  Mat4 scaled = test_pose(1);
  scaled.topLeftCorner<3, 3>() *= 1.01;  // |R^T R - I| = 0.0201
  refused(scaled, "pose-scaled", "0.02");
  Mat4 reflected = test_pose(1);
  reflected.col(0) *= -1;  // det -1: 1 + |det|
  refused(reflected, "pose-reflected", "2");
  Mat4 last_row = test_pose(1);
  last_row(3, 0) = 0.5;
  refused(last_row, "pose-last-row", "0.5");
}

TEST(PosePolicy, Open3dLogIsProjectedToo) {
  const fs::path root = scratch_dir("pose-icl-rounded");
  const fs::path seq = root / "living";
  std::string log;
  for (int i = 0; i < 2; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%05d", i);
    write_color(seq / "image" / (std::string(name) + ".jpg"), 16, 12, frame_rgb(i));
    write_depth(seq / "depth" / (std::string(name) + ".png"), 16, 12, i);
    const std::string rounded = rounded_line(test_pose(i), "%.4f");
    std::string rows;
    std::istringstream in(rounded);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        std::string v;
        in >> v;
        rows += v + (c < 3 ? " " : "\n");
      }
    }
    log += std::to_string(i) + " " + std::to_string(i) + " " + std::to_string(i + 1) + "\n" + rows;
  }
  write_text(seq / "trajectory.log", log);
  const auto dataset = open_dataset("icl", root.string(), "living");
  EXPECT_LT(rigid_error(*dataset->ground_truth(1)), 1e-12);
  bool counted = false, default_camera = false;
  for (const std::string& n : dataset->notes()) {
    counted |= contains(n, "2 of 2 poses");
    default_camera |= contains(n, "camera_primesense.json; using");
  }
  EXPECT_TRUE(counted);
  EXPECT_TRUE(default_camera) << "a missing camera file is said, not passed over";
}

TEST(PosePolicy, NearestRigidIsTheSvdProjection) {
  Mat4 m = test_pose(3);
  m.topLeftCorner<3, 3>() += 1e-3 * Eigen::Matrix3d::Ones();
  const Mat4 r = nearest_rigid(m);
  EXPECT_LT(rigid_error(r), 1e-14);
  EXPECT_TRUE((r.topRightCorner<3, 1>() == m.topRightCorner<3, 1>()));
  // Among rotations, the projection is closer to m than the original rotation was.
  EXPECT_LE((r - m).norm(), (test_pose(3) - m).norm() + 1e-15);
  EXPECT_TRUE(std::isinf(rigid_error(Mat4::Constant(std::numeric_limits<double>::infinity()))));
}

// ---- frames missing in the middle of a sequence ----

TEST(MissingFrames, AReplicaFrameMissingInTheMiddleIsAnErrorNamingIt) {
  const fs::path root = scratch_dir("missing-middle-frame");
  make_replica(root, "room", 4);
  fs::remove(root / "room" / "results" / "frame000002.jpg");
  const std::string msg = error_of([&] { open_dataset("replica", root.string(), "room"); });
  EXPECT_TRUE(contains(msg, (root / "room" / "results" / "frame000002.jpg").string())) << msg;
  EXPECT_TRUE(contains(msg, "missing")) << msg;
}

TEST(MissingFrames, AnIclImageMissingInTheMiddleIsAnErrorNamingIt) {
  const fs::path root = scratch_dir("missing-icl-frame");
  for (int i : {0, 1, 3}) {
    char name[32];
    std::snprintf(name, sizeof name, "%05d", i);
    write_color(root / "living" / "image" / (std::string(name) + ".jpg"), 16, 12, frame_rgb(i));
    write_depth(root / "living" / "depth" / (std::string(name) + ".png"), 16, 12, i);
  }
  const std::string msg = error_of([&] { open_dataset("icl", root.string(), "living"); });
  EXPECT_TRUE(contains(msg, "00002.jpg: missing")) << msg;
}

TEST(MissingFrames, ReplicaWithoutCamParamsSaysDefaultsAreUsed) {
  const fs::path root = scratch_dir("replica-no-cam-params");
  make_replica(root, "room", 2, true, /*cam_params=*/false);
  // The default camera is 1200x680: the 16x12 fixture's depth then fails to load, but opening
  // says which camera it took.
  const auto dataset = open_dataset("replica", root.string(), "room");
  ASSERT_EQ(dataset->notes().size(), 1u);
  EXPECT_TRUE(contains(dataset->notes()[0], "no cam_params.json")) << dataset->notes()[0];
}
