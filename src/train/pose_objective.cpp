// The choice between the device and the host pose objective.
#include "train/pose_objective.h"

#include "train/host_loops.h"
#if defined(HIERSLAM_WITH_VULKAN)
#include "raster/vulkan/device_loop.h"
#include "train/vulkan/device_pose_objective.h"
#endif

namespace hierslam::train {

std::unique_ptr<PoseObjective> make_pose_objective(const GaussianMap& map, const Frame& frame,
                                                   Rasterizer& rasterizer, const TrackingConfig& config,
                                                   bool* on_device) {
  if (on_device) *on_device = false;
#if defined(HIERSLAM_WITH_VULKAN)
  if (!host_loops_forced())
    if (const auto parts = vk::device_loop_parts(rasterizer)) {
      if (on_device) *on_device = true;
      return vk::make_device_pose_objective(*parts, map, frame.color, frame.depth, frame.intrinsics, config);
    }
#endif
  return make_host_pose_objective(map, frame, rasterizer, config);
}

}  // namespace hierslam::train
