#pragma once
// The tracking loss of a frame as a function of the pose, for the first-order tracker: the
// rasterizer's device objective when it has one, else the host objective (any rasterizer's
// forward and backward with tracking_loss of tracking.h), the reference.
#include <memory>

#include <hierslam/dataset.h>
#include <hierslam/rasterizer.h>
#include <hierslam/tracking.h>

namespace hierslam::tracking {

/// The host objective; `map`, `frame` and `rasterizer` must outlive it.
std::unique_ptr<PoseObjective> make_host_pose_objective(const GaussianMap& map, const Frame& frame,
                                                        Rasterizer& rasterizer,
                                                        const TrackingConfig& config);

/// The device objective of `rasterizer` unless it has none or HIERSLAM_HOST_LOOPS=1
/// (slam/host_loops.h), else the host objective. `on_device` (may be null) says which.
std::unique_ptr<PoseObjective> make_pose_objective(const GaussianMap& map, const Frame& frame,
                                                   Rasterizer& rasterizer,
                                                   const TrackingConfig& config,
                                                   bool* on_device = nullptr);

}  // namespace hierslam::tracking
