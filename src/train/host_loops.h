#pragma once
// Where the iterations of mapping and tracking run: on the rasterizer's device when the backend
// has device loops (train/vulkan/), else in the host loops (train/host/). HIERSLAM_HOST_LOOPS=1
// forces the host loops on every backend (benchmarks compare the two with it).
namespace hierslam::train {

/// Whether HIERSLAM_HOST_LOOPS is set to something other than "" or "0".
bool host_loops_forced();

}  // namespace hierslam::train
