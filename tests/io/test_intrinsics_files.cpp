// The camera intrinsics readers on bad image sizes. A width of 1e300 was converted to int
// unchecked (a double outside int's range: undefined behaviour, which UBSan reports; on x86 it
// became INT_MIN). Inputs made by hand after reading the code; fuzz_intrinsics reports the
// conversion on them.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <hierslam/error.h>

#include "io/intrinsics_files.h"
#include "test_support.h"

using namespace hierslam;

namespace {

std::string write_json(const std::string& name, const std::string& text) {
  const std::string path = (hierslam::testing::scratch_dir("intrinsics-files") / name).string();
  std::ofstream(path) << text;
  return path;
}

template <typename Read>
void expect_size_error(Read read, const std::string& key, const std::string& value) {
  try {
    read();
    ADD_FAILURE() << key << " = " << value << " was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"" + key + "\" must be a positive whole number of pixels, not " + value),
              std::string::npos)
        << e.what();
  }
}

}  // namespace

TEST(IntrinsicsFiles, ImageSizeOutsideIntIsAClearError) {
  const std::string cam = write_json(
      "cam_params.json",
      R"({"camera": {"w": 1e300, "h": 480, "fx": 600.0, "fy": 600.0, "cx": 319.5, "cy": 239.5}})");
  expect_size_error([&] { io::read_cam_params_json(cam); }, "w", "1e+300");

  const std::string open3d = write_json(
      "open3d.json", R"({"width": 640, "height": -3e9, "intrinsic_matrix": [525, 0, 0, 0, 525, 0, 319.5, 239.5, 1]})");
  expect_size_error([&] { io::read_open3d_intrinsics_json(open3d); }, "height", "-3000000000.0");
}

TEST(IntrinsicsFiles, ImageSizeMustBeWhole) {
  const std::string cam = write_json(
      "half.json",
      R"({"camera": {"w": 640.5, "h": 480, "fx": 600.0, "fy": 600.0, "cx": 319.5, "cy": 239.5}})");
  expect_size_error([&] { io::read_cam_params_json(cam); }, "w", "640.5");
  // A whole number written as a float is a size.
  const std::string whole = write_json(
      "whole.json",
      R"({"camera": {"w": 640.0, "h": 480, "fx": 600.0, "fy": 600.0, "cx": 319.5, "cy": 239.5}})");
  EXPECT_EQ(io::read_cam_params_json(whole).intrinsics.width, 640);
}
