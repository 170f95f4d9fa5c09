#pragma once
// Camera tracking against the map: find the world-to-camera pose of a new RGB-D frame that
// minimises the masked L1 tracking loss of docs/method.md,
//   L = sum over pixels with valid depth and silhouette > threshold of
//       depth_weight * |D - D_obs| + color_weight * sum_c |C_c - C_obs,c|,
// with the map held fixed. Two optimizers share this interface: Adam on the twist (as the
// reference, lowest-loss pose kept), Levenberg-Marquardt on Ceres, and "gn": Levenberg-Marquardt
// with the normal equations built from the rasterizer's per-pixel pose Jacobians. Any of them
// may start from an alignment stage (`align`): the frame aligned to one render of the map by
// dense Gauss-Newton on depth and intensity, with no render per step.
#include <memory>
#include <string>

#include <hierslam/dataset.h>
#include <hierslam/gaussian_map.h>
#include <hierslam/rasterizer.h>
#include <hierslam/se3.h>

namespace hierslam {

struct TrackingConfig {
  std::string optimizer = "adam";   ///< "adam", "ceres" or "gn"
  int iterations = 40;              ///< Adam steps, or the most Ceres / Gauss-Newton iterations
  double depth_weight = 1.0;
  double color_weight = 0.5;
  double silhouette_threshold = 0.99;
  /// Adam step sizes on the twist (translation rho in metres, rotation phi in radians).
  double lr_translation = 2e-3;
  double lr_rotation = 1e-3;
  /// Ceres: scale of the robust loss standing in for L1 (Huber-like), in loss units.
  double robust_scale = 0.002;
  /// Coarse-to-fine: number of extra half-resolution levels tracked first (0 = none).
  int pyramid_levels = 0;
  /// Ceres and gn: residuals (and Jacobians) on the pixels of this grid only (x and y multiples of
  /// it; 1 = every pixel). The loss that picks the kept pose always counts every pixel.
  int pixel_stride = 1;
  /// The alignment stage before the optimizer: on or off, its pyramid levels (1 = tracking
  /// resolution only), its most Gauss-Newton iterations per level, and the gate on a
  /// correspondence's depth difference at the finest level (metres; doubled per coarser level).
  bool align = false;
  int align_levels = 3;
  int align_iterations = 10;
  double align_max_depth_diff = 0.07;
  /// A track is reported as failed when fewer than this fraction of the valid-depth pixels
  /// are inside the mask, or when the final loss per masked pixel exceeds `loss_jump` times
  /// the previous frame's.
  double min_visible_fraction = 0.2;
  double loss_jump = 4.0;
};

/// Value and (optionally) gradients of the tracking loss of one render.
struct TrackingLoss {
  double value = 0;           ///< L
  size_t masked_pixels = 0;   ///< pixels counted
  size_t valid_pixels = 0;    ///< pixels with valid observed depth
};

/// Evaluates the tracking loss of `render` against `frame`; when `grad` is given, fills its
/// colour and depth images with dL/dC and dL/dD (the rest empty), ready for Rasterizer::backward.
TrackingLoss tracking_loss(const RenderResult& render, const Frame& frame,
                           const TrackingConfig& config, RenderGradInput* grad = nullptr);

struct TrackingResult {
  Mat4 world_to_camera = Mat4::Identity();  ///< the estimate
  double initial_loss = 0;   ///< loss at the initial pose
  double final_loss = 0;     ///< loss at the returned pose
  size_t masked_pixels = 0;  ///< pixels in the loss at the returned pose
  size_t valid_pixels = 0;
  int iterations = 0;        ///< optimizer iterations run
  int renders = 0;           ///< forward passes (each Ceres iteration may take several)
  double seconds = 0;
  bool failed = false;       ///< too few visible pixels or a loss jump (see TrackingConfig)
  std::string failure;       ///< why, when failed
};

class PoseOptimizer {
 public:
  virtual ~PoseOptimizer() = default;
  virtual std::string name() const = 0;
  /// Tracks `frame` starting from `initial_world_to_camera`. The map is not changed.
  virtual TrackingResult track(const GaussianMap& map, const Frame& frame,
                               const Mat4& initial_world_to_camera, Rasterizer& rasterizer,
                               const TrackingConfig& config) = 0;
};

/// "adam", "ceres" or "gn" (each behind the alignment stage); throws hierslam::Error naming the choices otherwise.
std::unique_ptr<PoseOptimizer> make_pose_optimizer(const std::string& name);

/// Constant-velocity prediction of the next world-to-camera pose from the last two:
/// T_next = (T_last T_prev^-1) T_last.
Mat4 predict_constant_velocity(const Mat4& previous, const Mat4& last);

}  // namespace hierslam
