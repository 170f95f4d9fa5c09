#pragma once
// Dense RGB-D alignment of a frame to one render of the map: the first stage of the "align"
// tracker (tracker_align.cpp). The map is rendered once at the predicted pose; that render (its
// colour as intensity, its depth where the silhouette passes the tracking threshold) is the
// target, the new frame the source. Gauss-Newton on the relative motion M (source camera ->
// target camera) minimises, over the frame's valid-depth pixels v with source point
// X = D_s(v) K^-1 v, p = M X and u = pi(p) its projection into the target,
//   r_D = D_t(u) - p_z              (depth, metres)
//   r_I = I_t(u) - I_s(v)           (intensity, mean of R, G, B)
// each scaled by the tracking loss's weight and under a Huber loss, coarse to fine on the frame
// pyramid (frame_pyramid.h). Correspondences whose |r_D| exceeds a gate, or whose target
// samples straddle a depth edge or the map's silhouette, are left out. This is the projective
// association of KinectFusion with the hybrid term of dense RGB-D odometry (Steinbrucker et
// al. 2011, Open3D's hybrid odometry), frame to model: no render beyond the first.
#include <vector>

#include <hierslam/dataset.h>
#include <hierslam/rasterizer.h>
#include <hierslam/se3.h>

namespace hierslam::tracking {

struct AlignmentSettings {
  int levels = 3;                ///< pyramid levels, coarsest first (1 = full resolution only)
  int iterations = 10;           ///< most Gauss-Newton iterations per level
  double max_depth_diff = 0.07;  ///< correspondence gate on |r_D|, metres
  double depth_weight = 1.0;     ///< r_D multiplier (the tracking loss's depth_weight)
  double color_weight = 0.5;     ///< r_I multiplier (the tracking loss's color_weight)
  double silhouette_threshold = 0.99;  ///< target pixels the map explains
};

/// One pyramid level of the target: intensity and depth (0 = none), sampled bilinearly; the
/// Jacobians use the interpolant's own derivatives.
struct AlignmentTarget {
  Intrinsics intrinsics;
  ImageF intensity, depth;
  ImageF usable;  ///< 1 where depth is valid and not on a depth edge (or next to a hole)
};

/// The target levels from a render (level 0 at the render's resolution).
std::vector<AlignmentTarget> alignment_targets(const RenderResult& render, const Intrinsics& intrinsics,
                                               const AlignmentSettings& settings);

/// The residuals and their Jacobians (rows: r_D, r_I; columns: the left twist of M,
/// translation first) of source pixel (x, y) of `source` at motion M. False when the pixel has
/// no correspondence (no valid depth, behind the camera, outside the target, unusable samples,
/// gate exceeded). Weights are not applied. Exposed for the finite-difference test.
bool alignment_residual(const AlignmentTarget& target, const Frame& source, int x, int y,
                        const Mat4& M, double max_depth_diff, Eigen::Vector2d* residual,
                        Eigen::Matrix<double, 2, 6>* jacobian);

struct AlignmentResult {
  Mat4 motion = Mat4::Identity();  ///< M, source camera -> target camera
  int iterations = 0;              ///< Gauss-Newton iterations over all levels
  size_t correspondences = 0;      ///< at the last iteration of the finest level
  double cost = 0;                 ///< Huber cost there, per correspondence
};

/// Aligns `frame` (the source, level 0 at the targets' level-0 resolution) to `targets`.
/// Starts from M = I (the frame at the render's pose).
AlignmentResult align_to_targets(const std::vector<AlignmentTarget>& targets, const Frame& frame,
                                 const AlignmentSettings& settings);

}  // namespace hierslam::tracking
