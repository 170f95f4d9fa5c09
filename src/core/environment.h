#pragma once
// The environment variables the library reads, all of them, in one place. Each is a switch for
// testing or for a user's machine, never needed for normal use; the README lists them.
//
//   HIERSLAM_SIMD                     CPU blends' SIMD variant: avx512, avx2 or sse2
//   HIERSLAM_HOST_LOOPS               1: mapping and tracking loops on the host, even on Vulkan
//   HIERSLAM_VULKAN_DEVICE            Vulkan device (index or name part) when none is asked for
//   HIERSLAM_VULKAN_NO_FLOAT_ATOMICS  1: the blends' float adds by compare-and-swap
//   HIERSLAM_VULKAN_FORCE_STAGING     1: every buffer through a staging copy
//   HIERSLAM_VULKAN_PASS_KEYS         N > 0: the blends' windows of N keys (device_quirks.h)
//   HIERSLAM_VULKAN_DETERMINISTIC     1: the backward blend's deterministic reduction
#include <string>

namespace hierslam::env {

/// Whether the variable is set to something other than "" or "0".
bool flag(const char* name);
/// Its text, "" when unset.
std::string text(const char* name);
/// Its value as a positive integer; 0 when unset, empty, not a number or not positive.
long positive_integer(const char* name);

}  // namespace hierslam::env
