// The host pose objective: any rasterizer's forward and backward with tracking.h's tracking_loss.
#include "train/pose_objective.h"

namespace hierslam::train {
namespace {

class HostPoseObjective final : public PoseObjective {
 public:
  HostPoseObjective(const GaussianMap& map, const Frame& frame, Rasterizer& rasterizer,
                    const TrackingConfig& config)
      : map_(map), frame_(frame), rasterizer_(rasterizer), config_(config) {
    settings_.render_semantics = false;  // tracking renders no semantic channels
  }

  PoseLoss evaluate(const Mat4& world_to_camera, bool gradient) override {
    const Camera camera{frame_.intrinsics, world_to_camera};
    const RenderResult render = rasterizer_.forward(map_, camera, settings_);
    RenderGradInput grad;
    const TrackingLoss loss = tracking_loss(render, frame_, config_, gradient ? &grad : nullptr);
    PoseLoss out;
    out.value = loss.value;
    out.masked_pixels = loss.masked_pixels;
    out.valid_pixels = loss.valid_pixels;
    if (gradient) out.gradient = rasterizer_.backward(map_, camera, settings_, render, grad).pose;
    return out;
  }

 private:
  const GaussianMap& map_;
  const Frame& frame_;
  Rasterizer& rasterizer_;
  TrackingConfig config_;
  RasterSettings settings_;
};

}  // namespace

std::unique_ptr<PoseObjective> make_host_pose_objective(const GaussianMap& map, const Frame& frame,
                                                        Rasterizer& rasterizer,
                                                        const TrackingConfig& config) {
  return std::make_unique<HostPoseObjective>(map, frame, rasterizer, config);
}

}  // namespace hierslam::train
