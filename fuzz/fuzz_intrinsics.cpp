// The camera intrinsics readers of src/io/intrinsics_files.cpp on arbitrary bytes, each on the
// same input: cam_params.json, Open3D's intrinsic json and ScanNet's 4x4 intrinsic matrix.
#include "io/intrinsics_files.h"

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = hierslam::io;
  using hierslam::fuzz::expect_value_or_error;
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  expect_value_or_error([&] { io::read_cam_params_json(path); });
  expect_value_or_error([&] { io::read_open3d_intrinsics_json(path); });
  expect_value_or_error([&] { io::read_scannet_intrinsics(path, 640, 480); });
  return 0;
}
