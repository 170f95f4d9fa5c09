// The Vulkan pose objective (device_pose_objective.h).
#include "train/vulkan/device_pose_objective.h"

#include <string>

#include <hierslam/error.h>

#include "raster/input_checks.h"
#include "raster/vulkan/push_constants.h"

namespace hierslam::vk {
namespace {

// The loss, the masked and the valid pixels: each the plain sum of one column of the partials
// (LossReducePush with that column's weight 1, the others 0).
class DevicePoseObjective final : public train::PoseObjective {
 public:
  DevicePoseObjective(const RasterizerParts& parts, const GaussianMap& map, const ImageF& color,
                      const ImageF& depth, const Intrinsics& intrinsics, const TrackingConfig& config)
      : lease_(parts.map_holder, "a device pose objective"), map_(parts.map), forward_(parts.forward), backward_(parts.backward),
        state_(std::make_shared<VulkanState>(parts.ctx, parts.map)), intrinsics_(intrinsics),
        loss_(parts.ctx, "tracking_loss"), reduce_(parts.ctx, "mapping_loss_reduce"), batch_(parts.ctx),
        observed_color_(parts.ctx, "tracking observed colour"),
        observed_depth_(parts.ctx, "tracking observed depth"), grad_color_(parts.ctx, "tracking dL/dcolor"),
        grad_depth_(parts.ctx, "tracking dL/ddepth"), partials_(parts.ctx, "tracking loss partial sums"),
        values_(parts.ctx, "tracking loss") {
    settings_.render_semantics = false;  // tracking renders no semantic channels
    const int W = intrinsics.width, H = intrinsics.height;
    raster::check_image_shape(color, W, H, 3, "pose objective: the frame's colour");
    raster::check_image_shape(depth, W, H, 1, "pose objective: the frame's depth");
    const size_t pixels = size_t(W) * size_t(H);
    if (pixels >= (size_t(1) << 24))
      throw Error("pose objective: " + std::to_string(pixels) + " pixels exceed the 2^24 its float counts hold exactly");
    push_.pixels = uint32_t(pixels);
    push_.depth_weight = float(config.depth_weight);
    push_.color_weight = float(config.color_weight);
    push_.threshold = float(config.silhouette_threshold);
    map_->sync(map);
    observed_color_.ensure(color.data.size() * sizeof(float));
    observed_color_.upload(color.data.data(), color.data.size() * sizeof(float));
    observed_depth_.ensure(depth.data.size() * sizeof(float));
    observed_depth_.upload(depth.data.data(), depth.data.size() * sizeof(float));
    grad_color_.ensure(3 * pixels * sizeof(float));
    grad_depth_.ensure(pixels * sizeof(float));
    values_.ensure(3 * sizeof(float));
  }

  train::PoseLoss evaluate(const Mat4& world_to_camera, bool gradient) override {
    VulkanState& s = *state_;
    s.camera = camera_push(Camera{intrinsics_, world_to_camera}, settings_);
    RenderResult r;
    forward_.run(s, false, r, /*download_images=*/false);

    Batch& b = batch_;
    uint32_t gx = 0, gy = 0;
    b.groups_for(loss_, push_.pixels, gx, gy);
    const uint32_t groups = gx * gy;
    partials_.ensure(3 * size_t(groups) * sizeof(float));
    b.dispatch(loss_,
               {{"color", &s.color}, {"depth", &s.depth}, {"silhouette", &s.silhouette},
                {"observed_color", &observed_color_}, {"observed_depth", &observed_depth_},
                {"grad_color", &grad_color_}, {"grad_depth", &grad_depth_},
                {"partials", &partials_}},
               push_, gx, gy);
    for (uint32_t column = 0; column < 3; ++column) {
      LossReducePush rp{groups, column, column == 0 ? 1.f : 0.f, column == 1 ? 1.f : 0.f,
                    column == 2 ? 1.f : 0.f, 1.f};
      b.dispatch(reduce_, {{"partials", &partials_}, {"loss_values", &values_}}, rp, 1);
    }
    if (gradient) {
      DeviceGradInput in;
      in.color = &grad_color_;
      in.depth = &grad_depth_;
      backward_.record(b, s, in, settings_);
    }
    b.submit_and_wait();

    float v[3];
    values_.download(v, sizeof v);
    train::PoseLoss out;
    out.value = v[0];
    out.masked_pixels = size_t(v[1]);
    out.valid_pixels = size_t(v[2]);
    if (gradient) {
      float pose[6];
      backward_.gradients().pose.download(pose, sizeof pose);
      for (int k = 0; k < 6; ++k) out.gradient[k] = pose[k];
    }
    return out;
  }

 private:
  ResidentMapLease lease_;  // first: taken before the resident map is touched
  std::shared_ptr<DeviceMap> map_;
  ForwardPass& forward_;
  BackwardPass& backward_;
  std::shared_ptr<VulkanState> state_;
  Intrinsics intrinsics_;
  RasterSettings settings_;
  TrackingLossPush push_{};
  Kernel loss_, reduce_;
  Batch batch_;
  Buffer observed_color_, observed_depth_, grad_color_, grad_depth_, partials_, values_;
};

}  // namespace

std::unique_ptr<train::PoseObjective> make_device_pose_objective(const RasterizerParts& parts, const GaussianMap& map,
                                                                 const ImageF& color, const ImageF& depth,
                                                                 const Intrinsics& intrinsics,
                                                                 const TrackingConfig& config) {
  return std::make_unique<DevicePoseObjective>(parts, map, color, depth, intrinsics, config);
}

}  // namespace hierslam::vk
