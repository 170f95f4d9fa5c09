#pragma once
// The SLAM system whose checkpoints fuzz_checkpoint reads and make_seeds writes: a checkpoint
// only loads into a system with the same config and intrinsics, so both take them from here.
#include <memory>

#include <hierslam/rasterizer.h>
#include <hierslam/slam.h>

namespace hierslam::fuzz {

inline Intrinsics checkpoint_intrinsics() {
  Intrinsics k;
  k.width = 8;
  k.height = 6;
  k.fx = k.fy = 8;
  k.cx = 3.5;
  k.cy = 2.5;
  return k;
}

inline SlamConfig checkpoint_config() {
  SlamConfig config;
  config.mapping.first_frame_iterations = 2;
  config.mapping.iterations = 2;
  config.tracking.iterations = 2;
  return config;
}

inline std::unique_ptr<SlamSystem> make_checkpoint_system() {
  return std::make_unique<SlamSystem>(checkpoint_config(), checkpoint_intrinsics(),
                                      make_cpu_rasterizer());
}

}  // namespace hierslam::fuzz
