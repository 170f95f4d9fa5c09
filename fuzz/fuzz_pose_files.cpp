// The ground-truth pose readers of src/io/pose_files.cpp on arbitrary bytes, each on the same
// input: Replica's matrix per line, ScanNet's pose matrix file, a plain 4x4 matrix file and the
// Open3D .log trajectory.
#include "io/pose_files.h"

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = hierslam::io;
  using hierslam::fuzz::expect_value_or_error;
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  expect_value_or_error([&] { io::read_matrix_per_line_trajectory(path); });
  expect_value_or_error([&] { io::read_pose_matrix_file(path); });
  expect_value_or_error([&] { io::read_matrix4_file(path, "matrix"); });
  expect_value_or_error([&] { io::read_open3d_log(path); });
  return 0;
}
