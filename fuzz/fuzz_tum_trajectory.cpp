// read_tum_trajectory (src/io/trajectory_files.cpp, src/io/text_files.cpp) on arbitrary bytes:
// the line splitter, the number parser and the pose checks.
#include <hierslam/dataset.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  hierslam::fuzz::expect_value_or_error([&] { hierslam::read_tum_trajectory(path); });
  return 0;
}
