// frames.jsonl (slam/run_files/frame_log.h): one line per frame, and a resume that keeps the
// lines of the frames before it and drops the rest (a line cut short included).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <hierslam/error.h>

#include "slam/run_files/frame_log.h"
#include "test_support.h"

using namespace hierslam;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines_of(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

FrameReport report(int index) {
  FrameReport r;
  r.index = index;
  r.tracked = index > 0;
  r.tracking.final_loss = index == 2 ? std::nan("") : 0.25 * index;
  r.tracking.failed = index == 3;
  r.tracking.failure = index == 3 ? "too few pixels" : "";
  return r;
}

}  // namespace

TEST(FrameLog, OneLinePerFrameAndResumeKeepsTheFramesBefore) {
  const fs::path p = hierslam::testing::scratch_dir("frame-log") / "frames.jsonl";
  Mat4 pose = Mat4::Identity();
  pose(0, 3) = 1.5;
  {
    FrameLog log(p, 0);
    for (int i = 0; i < 5; ++i) log.append(report(i), 0.1 * i, pose, 0.5, 100 + i, 1);
  }
  std::vector<std::string> lines = lines_of(p);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_NE(lines[0].find("\"frame\":0,"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("\"world_to_camera\":[1.0,0.0,0.0,1.5,"), std::string::npos) << lines[0];
  EXPECT_NE(lines[2].find("\"tracking_loss\":null"), std::string::npos) << "NaN is not JSON: " << lines[2];
  EXPECT_NE(lines[3].find("\"tracking_failure\":\"too few pixels\""), std::string::npos) << lines[3];
  EXPECT_NE(lines[4].find("\"gaussians\":104"), std::string::npos) << lines[4];

  // A run killed mid-line, resumed from its checkpoint at frame 3: frames 0-2 stay, then 3 on.
  {
    std::ofstream cut(p, std::ios::app);
    cut << "{\"frame\":5,\"world_to";
  }
  {
    FrameLog log(p, 3);
    log.append(report(3), 0.3, pose, 0.5, 103, 1);
  }
  lines = lines_of(p);
  ASSERT_EQ(lines.size(), 4u);
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(lines[size_t(i)].rfind("{", 0), 0u) << lines[size_t(i)];
  for (int i = 0; i < 4; ++i)
    EXPECT_NE(lines[size_t(i)].find("\"frame\":" + std::to_string(i) + ","), std::string::npos) << lines[size_t(i)];

  // A fresh run (first frame 0) starts an empty file.
  { FrameLog log(p, 0); }
  EXPECT_TRUE(lines_of(p).empty());
}

TEST(FrameLog, CameraJsonAndUnwritableFolders) {
  const fs::path dir = hierslam::testing::scratch_dir("frame-log-camera");
  write_camera_json(dir / "camera.json", Intrinsics{40, 41, 39.5, 22, 80, 45});
  std::ifstream in(dir / "camera.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"fy\": 41.0"), std::string::npos) << text;
  EXPECT_NE(text.find("\"width\": 80"), std::string::npos) << text;
  EXPECT_THROW(FrameLog(dir / "missing" / "frames.jsonl", 0), Error);
  EXPECT_THROW(write_camera_json(dir / "missing" / "camera.json", Intrinsics{}), Error);
}
