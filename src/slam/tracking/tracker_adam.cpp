// Adam on the pose twist, as the reference tracks (it runs Adam on a quaternion and a
// translation; here the step is a left-perturbation twist, so the learning rates are per
// metre and per radian). Each iteration evaluates the tracking loss and dL/dxi at the current
// pose (a PoseObjective: render, loss, backward) and applies T <- exp(-step) T; the lowest-loss
// pose is kept.
#include <chrono>
#include <limits>
#include <cmath>

#include <hierslam/interrupt.h>
#include <hierslam/tracking.h>

#include "slam/tracking/optimizers.h"
#include "train/pose_objective.h"
#include "slam/tracking/tracking_checks.h"

namespace hierslam::tracking {
namespace {

class AdamTracker final : public PoseOptimizer {
 public:
  std::string name() const override { return "adam"; }

  TrackingResult track(const GaussianMap& map, const Frame& frame, const Mat4& initial,
                       Rasterizer& rasterizer, const TrackingConfig& config) override {
    const auto t0 = std::chrono::steady_clock::now();
    Camera camera{frame.intrinsics, initial};

    TrackingResult result;
    result.world_to_camera = initial;
    double best = std::numeric_limits<double>::infinity();
    size_t initial_masked = 0;
    Vec6 m = Vec6::Zero(), v = Vec6::Zero();
    const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
    Vec6 lr;
    lr << config.lr_translation, config.lr_translation, config.lr_translation,
        config.lr_rotation, config.lr_rotation, config.lr_rotation;

    // Render, loss and gradient: on the rasterizer's device when it can (only the loss, the
    // counts and dL/dxi come back), else on the host (pose_objective.h).
    const std::unique_ptr<train::PoseObjective> objective = train::make_pose_objective(map, frame, rasterizer, config);
    for (int it = 0; it <= config.iterations; ++it) {
      throw_if_interrupted();  // Ctrl-C stops within the iteration (interrupt.h)
      const bool last = it == config.iterations;
      const train::PoseLoss loss = objective->evaluate(camera.world_to_camera, !last);
      ++result.renders;
      if (it == 0) result.initial_loss = loss.value;
      if (it == 0) initial_masked = loss.masked_pixels;
      // Keep the pose with the lowest loss per masked pixel among those that still see most
      // of what the start pose saw. The summed loss the gradient follows also drops when the
      // mask shrinks (a pose looking past the map's edge explains fewer pixels); comparing per
      // pixel, at a comparable coverage, does not reward that. (The runaway of the 300-frame
      // seed-7 sequence had another cause, found later: Gaussians beside the camera whose
      // unclamped EWA footprint veiled the whole image; the rasterizer clamps J now, see
      // tests/slam/test_tracking_recovery.cpp.)
      const double per_pixel = loss.masked_pixels ? loss.value / double(loss.masked_pixels) : 0.0;
      const bool comparable = double(loss.masked_pixels) >= kMinComparableCoverage * double(initial_masked);
      if (loss.masked_pixels > 0 && comparable && per_pixel < best) {
        best = per_pixel;
        result.world_to_camera = camera.world_to_camera;
        result.final_loss = loss.value;
        result.masked_pixels = loss.masked_pixels;
        result.valid_pixels = loss.valid_pixels;
      }
      if (it == 0 && loss.masked_pixels == 0) {
        result.valid_pixels = loss.valid_pixels;
        break;  // nothing to track against
      }
      if (last) break;
      ++result.iterations;
      if (!loss.gradient.allFinite()) {  // never step into garbage: keep the best pose so far
        result.failed = true;
        result.failure = "the pose gradient is not finite at iteration " + std::to_string(it);
        break;
      }
      // Adam with bias correction on the 6-vector dL/dxi.
      m = b1 * m + (1 - b1) * loss.gradient;
      v = b2 * v + (1 - b2) * loss.gradient.cwiseProduct(loss.gradient);
      const double c1 = 1 - std::pow(b1, it + 1), c2 = 1 - std::pow(b2, it + 1);
      Vec6 step;
      for (int k = 0; k < 6; ++k) step[k] = lr[k] * (m[k] / c1) / (std::sqrt(v[k] / c2) + eps);
      camera.world_to_camera = se3_orthonormalize(se3_left_update(-step, camera.world_to_camera));
    }
    if (!result.failed) check_tracking_result(result, config);
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
  }
};

}  // namespace

std::unique_ptr<PoseOptimizer> make_adam_tracker() { return std::make_unique<AdamTracker>(); }

}  // namespace hierslam::tracking
