#pragma once
// Opening a Vulkan device without building a rasterizer (resolve_backend's check): defined by
// the Vulkan backend, or by factory.cpp in builds without it (then it throws, as
// make_vulkan_rasterizer does).
#include <string>

namespace hierslam {

/// Opens (and closes) the device `selector` names; throws hierslam::Error when there is none.
void open_vulkan_device(const std::string& selector);

}  // namespace hierslam
