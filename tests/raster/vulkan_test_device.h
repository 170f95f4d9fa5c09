#pragma once
// The Vulkan context the tests share (made once per process), or why there is none: the
// Vulkan tests skip cleanly (GTEST_SKIP with the reason) on machines without a device.
#include <memory>
#include <string>

#include <hierslam/error.h>

#include "raster/vulkan/context.h"

namespace hierslam::testing {

inline std::shared_ptr<vk::Context> vulkan_context(std::string* why) {
  static std::shared_ptr<vk::Context> ctx;
  static std::string reason;
  static bool tried = false;
  if (!tried) {
    tried = true;
    try {
      ctx = vk::Context::create("");
    } catch (const Error& e) {
      reason = e.what();
    }
  }
  if (!ctx && why) *why = "no Vulkan device: " + reason;
  return ctx;
}

}  // namespace hierslam::testing

#define HS_REQUIRE_VULKAN(ctx)                                             \
  std::string hs_vulkan_why;                                               \
  auto ctx = ::hierslam::testing::vulkan_context(&hs_vulkan_why);          \
  if (!ctx) GTEST_SKIP() << hs_vulkan_why
