#pragma once
// The options the benchmarks of whole SLAM steps share (semantics, loops): the generated room's
// size and seed, the config, the mapping iterations and the repetitions.
#include <string>

#include "common/cli.h"

namespace hierslam::bench {

struct StepOptions {
  int width = 0, height = 0, iterations = 0, repeat = 0;
  uint64_t seed = 0;
  std::string config;
};

/// Declares --width, --height, --config, --iterations, --repeat and --seed on `args`.
inline void add_step_options(cli::Parser& args) {
  args.option("--width", "W", "image width (the resolution mapped and tracked)", "300");
  args.option("--height", "H", "image height", "170");
  args.option("--config", "FILE", "SLAM config (mapping and tracking settings)", "configs/replica_fast.json");
  args.option("--iterations", "N", "mapping iterations per step", "10");
  args.option("--repeat", "R", "repetitions (medians are reported)", "3");
  args.option("--seed", "S", "seed of the generated room", "1");
}

/// Reads them after args.parse(), failing with a usage message when one is out of range.
inline StepOptions read_step_options(const cli::Parser& args) {
  StepOptions o;
  o.width = int(args.get_int("--width"));
  o.height = int(args.get_int("--height"));
  o.iterations = int(args.get_int("--iterations"));
  o.repeat = int(args.get_int("--repeat"));
  o.seed = uint64_t(args.get_int("--seed"));
  o.config = args.get("--config");
  if (o.width < 16 || o.height < 16 || o.width > 16384 || o.height > 16384)
    args.fail("--width/--height must be in 16..16384");
  if (o.iterations < 1) args.fail("--iterations must be at least 1");
  if (o.repeat < 1) args.fail("--repeat must be at least 1");
  return o;
}

}  // namespace hierslam::bench
