// SlamSystem::load_checkpoint (src/slam/checkpoint.cpp) on arbitrary bytes. One system
// (checkpoint_setup.h) serves every input: a load that fails leaves it as it was, one that
// succeeds replaces its state with the input's, which the next load replaces again.
//
// Each input is sealed with the right checksum first (checkpoint_checksum.h): a mutated file
// would otherwise stop at the checksum check, and the parser behind it (what a crafted file with
// a right checksum reaches) would go untested.
#include <vector>

#include "checkpoint_setup.h"
#include "fuzz_input.h"
#include "slam/checkpoint_checksum.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::unique_ptr<hierslam::SlamSystem> slam = hierslam::fuzz::make_checkpoint_system();
  std::vector<char> sealed(data, data + size);
  hierslam::slam::reseal_checkpoint(sealed.data(), sealed.size());
  const std::string& path =
      hierslam::fuzz::input_file().write(reinterpret_cast<const uint8_t*>(sealed.data()), sealed.size());
  hierslam::fuzz::expect_value_or_error([&] { slam->load_checkpoint(path); });
  return 0;
}
