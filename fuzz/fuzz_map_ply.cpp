// load_map_ply (src/io/map_ply.cpp) on arbitrary bytes: the PLY header parser and the
// vertex data's size checks.
#include <hierslam/map_io.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  hierslam::fuzz::expect_value_or_error([&] { hierslam::load_map_ply(path); });
  return 0;
}
