#pragma once
// The tracking loss of a frame against a fixed map as a function of the camera pose: what a
// first-order tracker evaluates each iteration. A host objective (train/host/, any
// rasterizer's forward and backward with tracking.h's tracking_loss, the reference) and a
// device one (train/vulkan/, the Vulkan backend's); make_pose_objective() picks.
#include <memory>

#include <hierslam/dataset.h>
#include <hierslam/rasterizer.h>
#include <hierslam/tracking.h>

namespace hierslam::train {

/// The tracking loss at one pose.
struct PoseLoss {
  double value = 0;
  size_t masked_pixels = 0;  ///< pixels counted
  size_t valid_pixels = 0;   ///< pixels with observed depth > 0
  /// dL/dxi of the left update T_cw <- exp(xi^) T_cw (translation first), when asked for.
  Vec6 gradient = Vec6::Zero();
};

/// The Vulkan one keeps the frame, the render and the gradients on the device and reads back
/// the loss, two counts and the 6 gradient values.
class PoseObjective {
 public:
  virtual ~PoseObjective() = default;
  /// The loss at `world_to_camera` (tracking.h's tracking_loss with the config's weights and
  /// silhouette threshold) and, with `gradient`, its gradient.
  virtual PoseLoss evaluate(const Mat4& world_to_camera, bool gradient) = 0;
};

/// The host objective; `map`, `frame` and `rasterizer` must outlive it.
std::unique_ptr<PoseObjective> make_host_pose_objective(const GaussianMap& map, const Frame& frame,
                                                        Rasterizer& rasterizer, const TrackingConfig& config);

/// The device objective of `rasterizer` unless it has none or HIERSLAM_HOST_LOOPS=1
/// (train/host_loops.h), else the host objective. `on_device` (may be null) says which. A
/// device objective holds the rasterizer's resident map while it lives: the rasterizer refuses
/// other work meanwhile.
std::unique_ptr<PoseObjective> make_pose_objective(const GaussianMap& map, const Frame& frame,
                                                   Rasterizer& rasterizer, const TrackingConfig& config,
                                                   bool* on_device = nullptr);

}  // namespace hierslam::train
