// TUM-format trajectory files.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

TEST(TumTrajectory, WriteReadRoundTrip) {
  const fs::path dir = scratch_dir("traj-roundtrip");
  std::vector<StampedPose> poses;
  for (int i = 0; i < 20; ++i) {
    StampedPose p;
    p.timestamp = i < 10 ? i : 1305031102.160407 + 0.033 * i;  // frame indices and TUM times
    p.camera_to_world = test_pose(i);
    poses.push_back(p);
  }
  write_tum_trajectory((dir / "t.txt").string(), poses);
  const std::vector<StampedPose> back = read_tum_trajectory((dir / "t.txt").string());
  ASSERT_EQ(back.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(back[i].timestamp, poses[i].timestamp) << "timestamps are written exactly";
    EXPECT_LT((back[i].camera_to_world - poses[i].camera_to_world).cwiseAbs().maxCoeff(), 1e-8) << i;
  }
  // The format: one header comment, then "timestamp tx ty tz qx qy qz qw".
  const std::string text = read_bytes(dir / "t.txt");
  EXPECT_EQ(text.rfind("# timestamp tx ty tz qx qy qz qw\n0 ", 0), 0u) << text.substr(0, 80);
}

TEST(TumTrajectory, QuaternionConvention) {
  const fs::path dir = scratch_dir("traj-quat");
  // 90 degrees about z: qz = qw = sqrt(1/2), Hamilton convention, camera-to-world.
  write_text(dir / "t.txt", "5.5 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n");
  const auto poses = read_tum_trajectory((dir / "t.txt").string());
  ASSERT_EQ(poses.size(), 1u);
  const Mat4& T = poses[0].camera_to_world;
  EXPECT_NEAR(T(0, 1), -1, 1e-12);
  EXPECT_NEAR(T(1, 0), 1, 1e-12);
  EXPECT_NEAR(T(2, 2), 1, 1e-12);
  EXPECT_DOUBLE_EQ(T(0, 3), 1);
  EXPECT_DOUBLE_EQ(T(2, 3), 3);
  write_tum_trajectory((dir / "u.txt").string(), poses);
  EXPECT_NE(read_bytes(dir / "u.txt").find("5.5 1 2 3 0 0 0.707106781 0.707106781"), std::string::npos)
      << read_bytes(dir / "u.txt");
}

TEST(TumTrajectory, ErrorsNameFileAndLine) {
  const fs::path dir = scratch_dir("traj-errors");
  const std::string path = (dir / "t.txt").string();
  const auto message = [&](const std::string& text) {
    write_text(path, text);
    try {
      read_tum_trajectory(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("# c\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n").find(path + ":3"), std::string::npos);
  EXPECT_NE(message("1 0 0 0 0 0 0 1\n2 0 nan 0 0 0 0 1\n").find(path + ":2"), std::string::npos);
  EXPECT_NE(message("1 0 0 0 0 0 0 0\n").find(path + ":1"), std::string::npos);  // zero quaternion
  EXPECT_NE(message("1 0 0 0 0 0 zero 1\n").find("\"zero\""), std::string::npos);
  fs::remove(path);
  EXPECT_THROW(read_tum_trajectory(path), Error);
  EXPECT_THROW(write_tum_trajectory((dir / "no" / "such" / "dir.txt").string(), {}), Error);
}
