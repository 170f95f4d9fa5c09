// SlamSystem::load_checkpoint (src/slam/checkpoint.cpp) on arbitrary bytes. One system
// (checkpoint_setup.h) serves every input: a load that fails leaves it as it was, one that
// succeeds replaces its state with the input's, which the next load replaces again.
#include "checkpoint_setup.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::unique_ptr<hierslam::SlamSystem> slam = hierslam::fuzz::make_checkpoint_system();
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  hierslam::fuzz::expect_value_or_error([&] { slam->load_checkpoint(path); });
  return 0;
}
