#pragma once
// Where the iterations of mapping and tracking run: on the rasterizer's device when the backend
// offers a device MapOptimizer / PoseObjective, else in slam's host loops. HIERSLAM_HOST_LOOPS=1
// forces the host loops on every backend (benchmarks compare the two with it).
namespace hierslam::slam {

/// Whether HIERSLAM_HOST_LOOPS is set to something other than "" or "0".
bool host_loops_forced();

}  // namespace hierslam::slam
