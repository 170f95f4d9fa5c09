#pragma once
// Where devices depart from what the Vulkan backend may otherwise assume, in one place.
//
// Lavapipe (Mesa's llvmpipe Vulkan driver: CI and CPU-only machines) silently ends every loop
// of a shader invocation once all the invocation's loops together have run 65535 iterations
// (LP_MAX_TGSI_LOOP_ITERATIONS): no error, just a short loop and a wrong result. Kernels whose
// loop counts grow with the data (the blends over a tile's list, the semantic head's chunks)
// therefore split their work so that one invocation stays under a budget below that limit.
// GPUs have no such limit and run each in one go.
#include <cstdint>

#include "raster/vulkan/context.h"

namespace hierslam::vk::quirks {

/// Loop iterations after which lavapipe ends an invocation's loops.
constexpr uint64_t kLavapipeLoopLimit = 65535;

/// Whether `device` ends loops after kLavapipeLoopLimit iterations: a device of type "cpu",
/// which is lavapipe (or another software rasterizer, which may well do the same).
inline bool limits_loops(const DeviceInfo& device) { return device.type == "cpu"; }

/// HIERSLAM_VULKAN_PASS_KEYS (core/environment.h): a window of keys per blend dispatch forced
/// on any device (the tests cover several windows with it); 0 when unset.
uint32_t forced_keys_per_pass();

}  // namespace hierslam::vk::quirks
