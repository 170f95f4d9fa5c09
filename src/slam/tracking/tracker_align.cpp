// The alignment stage in front of every tracker (TrackingConfig::align): one render of the map
// at the initial (predicted) pose, the frame aligned to it by dense Gauss-Newton on depth and
// intensity, coarse to fine (render_alignment.h), and the optimizer started from the aligned
// pose. It costs one forward render and no backward pass; with it the optimizer starts within
// about a millimetre of its optimum instead of a frame's motion away, so it needs far fewer
// iterations.
#include <chrono>

#include <hierslam/tracking.h>

#include "slam/tracking/optimizers.h"
#include "slam/tracking/render_alignment.h"

namespace hierslam::tracking {

Mat4 align_to_map(const GaussianMap& map, const Frame& frame, const Mat4& initial,
                  Rasterizer& rasterizer, const TrackingConfig& config) {
  RasterSettings settings;
  settings.render_semantics = false;
  const RenderResult render = rasterizer.forward(map, Camera{frame.intrinsics, initial}, settings);
  AlignmentSettings align;
  align.levels = config.align_levels;
  align.iterations = config.align_iterations;
  align.max_depth_diff = config.align_max_depth_diff;
  align.depth_weight = config.depth_weight;
  align.color_weight = config.color_weight;
  align.silhouette_threshold = config.silhouette_threshold;
  const AlignmentResult aligned =
      align_to_targets(alignment_targets(render, frame.intrinsics, align), frame, align);
  // M maps the frame's camera to the render's: T_new = M^-1 T_initial.
  return se3_orthonormalize(se3_inverse(aligned.motion) * initial);
}

namespace {

class AlignFirst final : public PoseOptimizer {
 public:
  explicit AlignFirst(std::unique_ptr<PoseOptimizer> optimizer) : optimizer_(std::move(optimizer)) {}
  std::string name() const override { return optimizer_->name(); }

  TrackingResult track(const GaussianMap& map, const Frame& frame, const Mat4& initial,
                       Rasterizer& rasterizer, const TrackingConfig& config) override {
    if (!config.align) return optimizer_->track(map, frame, initial, rasterizer, config);
    const auto t0 = std::chrono::steady_clock::now();
    const Mat4 start = align_to_map(map, frame, initial, rasterizer, config);
    TrackingResult result = optimizer_->track(map, frame, start, rasterizer, config);
    result.renders += 1;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
  }

 private:
  std::unique_ptr<PoseOptimizer> optimizer_;
};

}  // namespace

std::unique_ptr<PoseOptimizer> with_alignment_stage(std::unique_ptr<PoseOptimizer> optimizer) {
  return std::make_unique<AlignFirst>(std::move(optimizer));
}

}  // namespace hierslam::tracking
