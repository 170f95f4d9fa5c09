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
/// Levenberg-Marquardt on the tracking loss with the normal equations accumulated from the
/// per-pixel pose Jacobians, no solver library (tracker_gn.cpp).
std::unique_ptr<PoseOptimizer> make_gn_tracker();

/// `initial` refined by aligning the frame to one render of the map there (tracker_align.cpp).
Mat4 align_to_map(const GaussianMap& map, const Frame& frame, const Mat4& initial,
                  Rasterizer& rasterizer, const TrackingConfig& config);
/// `optimizer` behind the alignment stage: when TrackingConfig::align is set, the frame is
/// aligned first and the optimizer starts from there (one render more).
std::unique_ptr<PoseOptimizer> with_alignment_stage(std::unique_ptr<PoseOptimizer> optimizer);

}  // namespace hierslam::tracking
