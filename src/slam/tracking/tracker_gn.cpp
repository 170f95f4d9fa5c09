// The Gauss-Newton tracker: Levenberg-Marquardt on the splatting tracking loss with the normal
// equations accumulated straight from the rasterizer's per-pixel pose Jacobians (one
// forward-mode pass per accepted step), without a solver library's per-residual machinery.
//
// Residuals per pixel with valid observed depth on the `pixel_stride` grid and inside the
// current render's mask (silhouette > threshold): r_D = depth_weight (D - D_obs) and
// r_c = color_weight (C_c - C_obs,c), Jacobians J = weight dD/dxi, weight dC_c/dxi (the mask
// held fixed, as the loss does). The L1 of the tracking loss is minimised by iteratively
// reweighted least squares: weight 1 / max(|r|, robust_scale) per residual, i.e. the Huber
// loss of scale robust_scale up to a constant factor. A step solves
// (H + lambda diag H) dxi = -g with H = sum w J^T J, g = sum w J^T r, and T <- exp(dxi) T.
// Each candidate costs one render; it is accepted when its loss per masked pixel is lower at a
// comparable coverage (the Adam tracker's rule), and lambda shrinks; else lambda grows and the
// step is retried from the same pose and Jacobians. The lowest-loss pose is kept.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Cholesky>

#include <hierslam/interrupt.h>
#include <hierslam/tracking.h>

#include "slam/tracking/optimizers.h"
#include "slam/tracking/tracking_checks.h"

namespace hierslam::tracking {
namespace {

/// Steps below this norm (metres and radians) end the solve.
constexpr double kConvergedStep = 1e-6;
/// Two rejected steps in a row end it too: the loss is only piecewise smooth (mask, L1 kink).
constexpr int kMaxRejectedInARow = 2;

struct NormalEquations {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Vec6 g = Vec6::Zero();
};

/// H and g of the render at one pose, row by row in parallel, summed in row order.
NormalEquations normal_equations(const RenderResult& render, const PoseJacobian& jacobian,
                                 const Frame& frame, const TrackingConfig& config, int stride) {
  const int W = frame.depth.width, H = frame.depth.height;
  const float threshold = float(config.silhouette_threshold);
  const double wd = config.depth_weight, wc = config.color_weight;
  const double floor = std::max(config.robust_scale, 1e-12);
  std::vector<NormalEquations> rows(static_cast<size_t>((H + stride - 1) / stride));
#pragma omp parallel for schedule(static)
  for (int row = 0; row < int(rows.size()); ++row) {
    const int y = row * stride;
    NormalEquations& ne = rows[size_t(row)];
    const auto add = [&](double r, const float* dxi, double weight) {
      Eigen::Matrix<double, 6, 1> J;
      for (int k = 0; k < 6; ++k) J[k] = weight * double(dxi[k]);
      const double w = 1.0 / std::max(std::abs(r), floor);  // IRLS for |r|
      ne.H.noalias() += w * J * J.transpose();
      ne.g.noalias() += (w * r) * J;
    };
    for (int x = 0; x < W; x += stride) {
      const size_t p = size_t(y) * size_t(W) + size_t(x);
      const float d_obs = frame.depth.data[p];
      if (!(d_obs > 0.f) || !(render.silhouette.data[p] > threshold)) continue;
      const float* J = jacobian.at(x, y);  // channel-major: [6 c + k]
      add(wd * (double(render.depth.data[p]) - d_obs), J + 6 * 3, wd);
      for (int c = 0; c < 3; ++c)
        add(wc * (double(render.color.data[3 * p + c]) - frame.color.data[3 * p + c]), J + 6 * c, wc);
    }
  }
  NormalEquations total;
  for (const NormalEquations& r : rows) total.H += r.H, total.g += r.g;
  return total;
}

class GaussNewtonTracker final : public PoseOptimizer {
 public:
  std::string name() const override { return "gn"; }

  TrackingResult track(const GaussianMap& map, const Frame& frame, const Mat4& initial,
                       Rasterizer& rasterizer, const TrackingConfig& config) override {
    const auto t0 = std::chrono::steady_clock::now();
    RasterSettings settings;
    settings.render_semantics = false;
    const int stride = std::max(1, config.pixel_stride);
    TrackingResult result;
    result.world_to_camera = initial;

    const auto render_at = [&](const Mat4& pose) {
      ++result.renders;
      return rasterizer.forward(map, Camera{frame.intrinsics, pose}, settings);
    };
    RenderResult best_render = render_at(initial);
    TrackingLoss best_loss = tracking_loss(best_render, frame, config);
    result.initial_loss = result.final_loss = best_loss.value;
    result.masked_pixels = best_loss.masked_pixels;
    result.valid_pixels = best_loss.valid_pixels;
    const size_t initial_masked = best_loss.masked_pixels;
    const auto per_pixel = [](const TrackingLoss& l) { return l.value / double(std::max<size_t>(1, l.masked_pixels)); };

    double lambda = 1e-3;
    int rejected_in_a_row = 0;
    NormalEquations ne;
    bool have_equations = false;
    for (int it = 0; it < config.iterations && initial_masked > 0; ++it) {
      throw_if_interrupted();
      if (!have_equations) {
        const PoseJacobian J = rasterizer.pose_jacobian(map, Camera{frame.intrinsics, result.world_to_camera},
                                                        settings, best_render, stride);
        ne = normal_equations(best_render, J, frame, config, stride);
        have_equations = true;
      }
      Eigen::Matrix<double, 6, 6> A = ne.H;
      A.diagonal() *= 1.0 + lambda;
      const Vec6 step = A.ldlt().solve(-ne.g);
      ++result.iterations;
      if (!step.allFinite()) {
        result.failed = true;
        result.failure = "the Gauss-Newton step is not finite at iteration " + std::to_string(it);
        break;
      }
      const Mat4 candidate = se3_orthonormalize(se3_left_update(step, result.world_to_camera));
      RenderResult render = render_at(candidate);
      const TrackingLoss loss = tracking_loss(render, frame, config);
      const bool comparable = double(loss.masked_pixels) >= kMinComparableCoverage * double(initial_masked);
      if (loss.masked_pixels > 0 && comparable && per_pixel(loss) < per_pixel(best_loss)) {
        result.world_to_camera = candidate;
        best_render = std::move(render);
        best_loss = loss;
        have_equations = false;
        lambda = std::max(1e-6, lambda / 3);
        rejected_in_a_row = 0;
      } else {
        lambda = std::max(10 * lambda, 0.1);  // towards a short gradient step
        if (++rejected_in_a_row >= kMaxRejectedInARow) break;
      }
      if (step.norm() < kConvergedStep) break;
    }
    result.final_loss = best_loss.value;
    result.masked_pixels = best_loss.masked_pixels;
    result.valid_pixels = best_loss.valid_pixels;
    if (!result.failed) check_tracking_result(result, config);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
  }
};

}  // namespace

std::unique_ptr<PoseOptimizer> make_gn_tracker() { return std::make_unique<GaussNewtonTracker>(); }

}  // namespace hierslam::tracking
