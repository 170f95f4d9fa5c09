// load_slam_config (src/slam/config.cpp) on arbitrary bytes: the sections, keys, types and
// ranges; a config that loads must also write back (slam_config_to_json) and load again.
#include <hierslam/slam.h>

#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = hierslam::fuzz::input_file().write(data, size);
  hierslam::fuzz::expect_value_or_error([&] {
    const hierslam::SlamConfig config = hierslam::load_slam_config(path);
    // What a run writes into its folder must read back as the same config.
    const std::string json = hierslam::slam_config_to_json(config);
    const std::string& again = hierslam::fuzz::input_file().write(
        reinterpret_cast<const uint8_t*>(json.data()), json.size());
    if (hierslam::slam_config_to_json(hierslam::load_slam_config(again)) != json) {
      std::fprintf(stderr, "config does not survive a round trip:\n%s\n", json.c_str());
      std::abort();
    }
  });
  return 0;
}
