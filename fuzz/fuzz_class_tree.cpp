// ClassTree::load (src/semantics/tree_file.cpp, class_tree.cpp) on arbitrary bytes: the JSON
// fields and every check of ClassTree::build (ids, parents, cycles, levels, leaves).
#include <hierslam/semantics.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  hierslam::fuzz::expect_value_or_error([&] { hierslam::ClassTree::load(path); });
  return 0;
}
