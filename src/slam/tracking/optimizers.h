#pragma once
// The pose optimizers behind make_pose_optimizer (tracking.h).
#include <memory>

#include <hierslam/tracking.h>

namespace hierslam::tracking {

/// Adam on the twist, lowest-loss pose kept (tracker_adam.cpp).
std::unique_ptr<PoseOptimizer> make_adam_tracker();
/// Gauss-Newton / Levenberg-Marquardt on Ceres with analytic per-pixel Jacobians from the
/// rasterizer's forward-mode pose pass (tracker_ceres.cpp).
std::unique_ptr<PoseOptimizer> make_ceres_tracker();

}  // namespace hierslam::tracking
