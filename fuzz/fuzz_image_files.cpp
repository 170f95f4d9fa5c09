// The image loaders of src/io/image_files.cpp on arbitrary bytes, each on the same input:
// colour, depth and label images. What is fuzzed is our wrapper (empty and truncated files,
// the PNG/JPEG end markers, the pixel-type checks, the label conversion), not OpenCV's
// decoders: OpenCV is not instrumented, so libFuzzer sees no coverage inside it, and
// scripts/fuzz.sh caps the input size so that each decode stays fast.
#include "io/image_files.h"

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = hierslam::io;
  using hierslam::fuzz::expect_value_or_error;
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  expect_value_or_error([&] { io::read_color_file(path); });
  expect_value_or_error([&] { io::read_depth_file(path); });
  expect_value_or_error([&] { io::read_label_file(path); });
  return 0;
}
