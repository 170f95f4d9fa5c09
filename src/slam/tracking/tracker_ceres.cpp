// The second-order tracker: Levenberg-Marquardt on Ceres over the world-to-camera pose, with
// the analytic per-pixel Jacobians of the rasterizer's forward-mode pose pass.
//
// Problem: one parameter block, T_cw as (t, q) on the SE(3) manifold of se3_manifold.h (the
// tangent is the engine's left twist). One residual block of one residual per pixel and
// channel, on the pixels with valid observed depth (on the pixel_stride grid):
//   r_depth = depth_weight (D - D_obs),  r_c = color_weight (C_c - C_obs,c),
// each under a Huber loss of scale robust_scale, which stands in for the L1 of the tracking
// loss: for |r| > a, rho(r^2) = 2 a |r| - a^2, i.e. the weighted L1 up to a factor 2a.
//
// The mask. The tracking loss counts a pixel only where the current render's silhouette
// exceeds silhouette_threshold, and the mask changes as the pose moves. Here every evaluation
// uses the mask of its own render: residual blocks of pixels outside it return 0 (with a zero
// Jacobian), so the Ceres cost is the Huber version of exactly the loss at that pose. Because
// leaving the mask lowers that cost without any gradient asking for it, a candidate pose that
// keeps fewer than half of the masked pixels of the level's starting pose is rejected: its
// evaluation fails, and LM shrinks its trust region as for any unsuccessful step.
//
// Cost: each new point Ceres evaluates is one forward render; where it also asks for
// Jacobians (after an accepted step) the same render gets one pose-Jacobian pass. The
// lowest-loss pose by the L1 tracking loss at full resolution among every pose rendered is
// kept. With pyramid_levels > 0 the frame is first tracked on half-resolution copies
// (frame_pyramid.h, intrinsics scaled), coarsest first, each level starting from the last,
// on the stride grid halved per level. Failure is judged as for the Adam tracker
// (check_tracking_result: too few masked pixels); the loss jump needs the previous frame and
// is the SLAM loop's to judge.
#include <algorithm>
#include <chrono>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include <ceres/ceres.h>

#include <hierslam/interrupt.h>
#include <hierslam/tracking.h>

#include "slam/tracking/frame_pyramid.h"
#include "slam/tracking/optimizers.h"
#include "slam/tracking/se3_manifold.h"
#include "slam/tracking/tracking_checks.h"

namespace hierslam::tracking {
namespace {

/// A candidate must keep this fraction of the level's starting masked pixels (see above).
constexpr double kMinKeptMask = 0.5;

/// The render at the point Ceres is about to evaluate, and its pose Jacobian when asked for.
class RenderAtPose final : public ceres::EvaluationCallback {
 public:
  using Observer = std::function<void(const Mat4&, const RenderResult&)>;

  RenderAtPose(const GaussianMap& map, const Frame& frame, Rasterizer& rasterizer,
               const RasterSettings& settings, const TrackingConfig& config,
               const std::vector<uint32_t>& pixels, int stride, const double* x, Observer observer)
      : map_(map), rasterizer_(rasterizer), settings_(settings), pixels_(pixels), stride_(stride),
        threshold_(float(config.silhouette_threshold)), x_(x), observer_(std::move(observer)) {
    camera_.intrinsics = frame.intrinsics;
  }

  /// Ceres has written the point into the parameter block (it does so when a problem has an
  /// evaluation callback). A point already rendered is not rendered again, whatever the flag.
  void PrepareForEvaluation(bool evaluate_jacobians, bool /*new_evaluation_point*/) override {
    if (!rendered_ || !std::equal(x_, x_ + 7, rendered_x_)) render();
    if (evaluate_jacobians && !has_jacobian_) {
      jacobian_ = rasterizer_.pose_jacobian(map_, camera_, settings_, render_, stride_);
      manifold_.MinusJacobian(rendered_x_, minus_jacobian_);
      has_jacobian_ = true;
      ++jacobian_passes_;
    }
  }

  bool in_mask(uint32_t pixel) const { return render_.silhouette.data[pixel] > threshold_; }
  /// False for a candidate that lost too much of the mask, or a point other than the rendered.
  bool usable(const double* x) const { return usable_ && std::equal(x, x + 7, rendered_x_); }
  float rendered(uint32_t pixel, int channel) const {
    return channel < 3 ? render_.color.data[3 * size_t(pixel) + channel] : render_.depth.data[pixel];
  }
  /// The 6 derivatives d(channel)/dxi of a pixel (channel 0..2 colour, 3 depth).
  const float* jacobian(uint32_t pixel, int channel) const {
    return jacobian_.image.data.data() + size_t(pixel) * PoseJacobian::kWidth + 6 * channel;
  }
  /// d xi / d x (6 x 7 row-major) at the rendered point.
  const double* minus_jacobian() const { return minus_jacobian_; }
  size_t reference_masked() const { return reference_masked_; }
  int renders() const { return renders_; }
  int jacobian_passes() const { return jacobian_passes_; }

 private:
  void render() {
    std::copy(x_, x_ + 7, rendered_x_);
    camera_.world_to_camera = parameters_to_pose(x_);
    render_ = rasterizer_.forward(map_, camera_, settings_);
    ++renders_;
    rendered_ = true;
    has_jacobian_ = false;
    size_t masked = 0;
    for (uint32_t p : pixels_) masked += in_mask(p);
    if (renders_ == 1) reference_masked_ = masked;
    usable_ = masked > 0 && double(masked) >= kMinKeptMask * double(reference_masked_);
    if (observer_) observer_(camera_.world_to_camera, render_);
  }

  const GaussianMap& map_;
  Rasterizer& rasterizer_;
  const RasterSettings& settings_;
  const std::vector<uint32_t>& pixels_;
  const int stride_;
  const float threshold_;
  const double* x_;  // the parameter block
  Observer observer_;
  Se3LeftManifold manifold_;
  Camera camera_;
  RenderResult render_;
  PoseJacobian jacobian_;
  double rendered_x_[7] = {};
  double minus_jacobian_[42] = {};
  bool rendered_ = false, has_jacobian_ = false, usable_ = false;
  size_t reference_masked_ = 0;
  int renders_ = 0, jacobian_passes_ = 0;
};

/// r = weight (rendered - observed) of one channel of one pixel, 0 outside the current mask.
/// Jacobian in the ambient coordinates: J_ambient = weight J_xi MinusJacobian(x), so that
/// Ceres' J_ambient PlusJacobian(x) is the twist Jacobian weight J_xi.
class PixelChannelResidual final : public ceres::SizedCostFunction<1, 7> {
 public:
  PixelChannelResidual(const RenderAtPose* at, uint32_t pixel, int channel, float weight,
                       float observed)
      : at_(at), pixel_(pixel), channel_(channel), weight_(weight), observed_(observed) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!at_->usable(parameters[0])) return false;
    const bool inside = at_->in_mask(pixel_);
    residuals[0] = inside ? double(weight_) * (double(at_->rendered(pixel_, channel_)) - observed_) : 0.0;
    if (jacobians && jacobians[0]) {
      double* J = jacobians[0];
      std::fill(J, J + 7, 0.0);
      if (inside) {
        const float* dxi = at_->jacobian(pixel_, channel_);
        const double* M = at_->minus_jacobian();
        for (int k = 0; k < 6; ++k) {
          const double g = double(weight_) * double(dxi[k]);
          for (int a = 0; a < 7; ++a) J[a] += g * M[7 * k + a];
        }
      }
    }
    return true;
  }

 private:
  const RenderAtPose* at_;
  uint32_t pixel_;
  int channel_;
  float weight_, observed_;
};

/// Pixels with valid observed depth on the stride grid.
std::vector<uint32_t> residual_pixels(const Frame& frame, int stride) {
  std::vector<uint32_t> pixels;
  const int W = frame.depth.width, H = frame.depth.height;
  for (int y = 0; y < H; y += stride)
    for (int x = 0; x < W; x += stride)
      if (frame.depth.at(x, y) > 0.f) pixels.push_back(uint32_t(y) * uint32_t(W) + uint32_t(x));
  return pixels;
}

/// Renders are the cost: a level stops once a step changes the cost by < 1e-3 relative or the
/// pose by < 1e-5 (relative to |x| ~ 1: ~10 um), far below what the tests ask, or after two
/// unsuccessful steps in a row (StopAfterFailedSteps). Coarse pyramid levels only have to
/// bring the pose into the basin of the next: a quarter of the iterations, looser tolerances.
ceres::Solver::Options solver_options(const TrackingConfig& config, bool coarse) {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_QR;  // 6 unknowns
  o.max_num_iterations = coarse ? std::max(1, config.iterations / 4) : std::max(0, config.iterations);
  o.function_tolerance = coarse ? 1e-2 : 1e-6;
  o.parameter_tolerance = coarse ? 1e-4 : 1e-8;
  o.num_threads = 1;  // the residual blocks only read the shared render
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  return o;
}

/// Stops a solve after two unsuccessful steps in a row. The cost is only piecewise smooth (the
/// mask and the Huber kink move with the pose), and where two damped steps both failed the
/// further halvings of the trust region LM would try cost a render each for little gain.
class StopAfterFailedSteps final : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    // An interrupt ends the solve here; solve_level then throws Interrupted (an exception
    // must not cross Ceres' own frames).
    if (interrupt_requested()) return ceres::SOLVER_ABORT;
    if (s.iteration == 0) return ceres::SOLVER_CONTINUE;  // the start, no step taken
    failed_in_a_row_ = s.step_is_successful ? 0 : failed_in_a_row_ + 1;
    return failed_in_a_row_ >= 2 ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  int failed_in_a_row_ = 0;
};

struct LevelOutcome {
  Mat4 pose;
  int iterations = 0, renders = 0;
};

/// One Ceres solve on one pyramid level from `start`.
LevelOutcome solve_level(const GaussianMap& map, const Frame& frame, Rasterizer& rasterizer,
                         const RasterSettings& settings, const TrackingConfig& config, int stride,
                         const Mat4& start, bool coarse, RenderAtPose::Observer observer) {
  double x[7];
  pose_to_parameters(start, x);
  const std::vector<uint32_t> pixels = residual_pixels(frame, stride);
  RenderAtPose at(map, frame, rasterizer, settings, config, pixels, stride, x, std::move(observer));
  at.PrepareForEvaluation(false, true);  // the start: its mask is the reference
  LevelOutcome out;
  out.pose = parameters_to_pose(x);
  if (at.reference_masked() == 0 || config.iterations <= 0) {
    out.renders = at.renders();
    return out;
  }

  std::deque<PixelChannelResidual> residuals;  // cost functions are not movable
  const float wd = float(config.depth_weight), wc = float(config.color_weight);
  for (uint32_t p : pixels) {
    residuals.emplace_back(&at, p, 3, wd, frame.depth.data[p]);
    for (int c = 0; c < 3; ++c) residuals.emplace_back(&at, p, c, wc, frame.color.data[3 * size_t(p) + c]);
  }

  Se3LeftManifold manifold;
  ceres::HuberLoss robust(config.robust_scale);
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.evaluation_callback = &at;
  ceres::Problem problem(po);
  problem.AddParameterBlock(x, 7, &manifold);
  for (PixelChannelResidual& r : residuals) problem.AddResidualBlock(&r, &robust, x);

  ceres::Solver::Options options = solver_options(config, coarse);
  StopAfterFailedSteps stop;
  options.callbacks.push_back(&stop);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  throw_if_interrupted();
  out.pose = parameters_to_pose(x);
  out.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  out.renders = at.renders();
  return out;
}

class CeresTracker final : public PoseOptimizer {
 public:
  std::string name() const override { return "ceres"; }

  TrackingResult track(const GaussianMap& map, const Frame& frame, const Mat4& initial,
                       Rasterizer& rasterizer, const TrackingConfig& config) override {
    const auto t0 = std::chrono::steady_clock::now();
    RasterSettings settings;
    settings.render_semantics = false;  // tracking renders no semantic channels
    TrackingResult result;
    result.world_to_camera = initial;
    double best = std::numeric_limits<double>::infinity();
    bool first = true;
    // Every full-resolution render is a candidate for the kept pose.
    const auto consider = [&](const Mat4& pose, const RenderResult& render) {
      const TrackingLoss loss = tracking_loss(render, frame, config);
      if (first) {
        result.initial_loss = loss.value;
        result.valid_pixels = loss.valid_pixels;
        first = false;
      }
      if (loss.masked_pixels > 0 && loss.value < best) {
        best = loss.value;
        result.world_to_camera = pose;
        result.final_loss = loss.value;
        result.masked_pixels = loss.masked_pixels;
        result.valid_pixels = loss.valid_pixels;
      }
    };

    const std::vector<Frame> levels = frame_pyramid(frame, std::max(0, config.pyramid_levels));
    if (levels.size() > 1) {  // the initial pose's loss, at full resolution
      const RenderResult render = rasterizer.forward(map, Camera{frame.intrinsics, initial}, settings);
      ++result.renders;
      consider(initial, render);
    }
    Mat4 pose = initial;
    const int stride = std::max(1, config.pixel_stride);
    for (int l = int(levels.size()) - 1; l >= 0; --l) {
      const LevelOutcome o =
          solve_level(map, levels[size_t(l)], rasterizer, settings, config,
                      std::max(1, stride >> l), pose, l > 0, l == 0 ? RenderAtPose::Observer(consider) : nullptr);
      pose = o.pose;
      result.iterations += o.iterations;
      result.renders += o.renders;
    }
    check_tracking_result(result, config);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
  }
};

}  // namespace

std::unique_ptr<PoseOptimizer> make_ceres_tracker() { return std::make_unique<CeresTracker>(); }

}  // namespace hierslam::tracking
