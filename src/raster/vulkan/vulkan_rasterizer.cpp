// The public Vulkan backend: adapts GaussianMap and Camera to the device stages, keeps the map
// resident between calls, and hands the backward pass and pose Jacobian to backward_pass.h.
#include <sstream>
#include <string>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

#include "raster/input_checks.h"
#include "raster/vulkan/backward_pass.h"
#include "raster/vulkan/device_loop.h"
#include "raster/vulkan_device.h"
#include "raster/vulkan/forward_pass.h"

namespace hierslam {
namespace {

class VulkanRasterizer final : public Rasterizer {
 public:
  explicit VulkanRasterizer(std::shared_ptr<vk::Context> ctx)
      : ctx_(ctx), map_(std::make_shared<vk::DeviceMap>(ctx)), forward_(ctx),
        map_holder_(std::make_shared<std::string>()) {}

  std::string name() const override { return "vulkan"; }

  RenderResult forward(const GaussianMap& map, const Camera& camera,
                       const RasterSettings& settings) override {
    check_map_free("forward");
    const vk::CameraBlock cam = vk::camera_push(camera, settings);
    map_->sync(map);
    // Reuse the buffers of a state whose result has been dropped (a frame loop keeps at most
    // the previous one alive while rendering the next).
    std::shared_ptr<vk::VulkanState> state;
    for (auto& s : states_)
      if (s.use_count() == 1) state = s;
    if (!state) {
      state = std::make_shared<vk::VulkanState>(ctx_, map_);
      if (states_.size() < 4) states_.push_back(state);
    }
    state->camera = cam;
    RenderResult r;
    forward_.run(*state, settings.render_semantics, r, /*download_images=*/true, settings.semantic_pixels);
    r.state = state;
    return r;
  }

  MapGradients backward(const GaussianMap& map, const Camera& camera, const RasterSettings& settings,
                        const RenderResult& fwd, const RenderGradInput& grad) override {
    check_map_free("backward");
    vk::VulkanState& state = state_of(fwd, map, camera, settings, "backward");
    return backward_pass().run(state, grad, settings);
  }

  PoseJacobian pose_jacobian(const GaussianMap& map, const Camera& camera, const RasterSettings& settings,
                             const RenderResult& fwd, int stride) override {
    if (stride < 1) throw Error("rasterizer pose_jacobian: stride must be >= 1");
    check_map_free("pose_jacobian");
    vk::VulkanState& state = state_of(fwd, map, camera, settings, "pose_jacobian");
    return backward_pass().pose_jacobian(state, stride);
  }

  uint64_t transferred_bytes() const override { return ctx_->transferred_bytes(); }

  // What the device loops borrow.
  vk::RasterizerParts parts() { return {ctx_, map_, forward_, backward_pass(), map_holder_}; }

 private:
  void check_map_free(const char* what) const {
    if (!map_holder_->empty())
      throw Error(std::string("vulkan rasterizer: ") + what + " while " + *map_holder_ +
                  " holds the resident map (finish or destroy it first)");
  }

  // Made on first use: forward-only users (rendering) do not build the adjoint pipelines.
  vk::BackwardPass& backward_pass() {
    if (!backward_) backward_ = std::make_unique<vk::BackwardPass>(ctx_);
    return *backward_;
  }

  vk::VulkanState& state_of(const RenderResult& fwd, const GaussianMap& map, const Camera& camera,
                            const RasterSettings& settings, const char* what) {
    // The state is shared with the result, which is const; the device buffers in it are the
    // backend's own scratch, so handing them out mutable is safe.
    auto* state = dynamic_cast<const vk::VulkanState*>(fwd.state.get());
    if (!state) throw Error(std::string("rasterizer ") + what + ": the forward result is not from the vulkan backend");
    const vk::CameraBlock cam = vk::camera_push(camera, settings);
    if (state->N != map.size() || state->width != int(cam.size.x) || state->height != int(cam.size.y))
      throw Error(std::string("rasterizer ") + what + ": map or image size changed since the forward pass");
    // No map sync here: the interface requires the map of the forward pass, which is on the
    // device already (a sync would cost a comparison of the whole map per call).
    return const_cast<vk::VulkanState&>(*state);
  }

  std::shared_ptr<vk::Context> ctx_;
  std::shared_ptr<vk::DeviceMap> map_;
  vk::ForwardPass forward_;
  std::unique_ptr<vk::BackwardPass> backward_;
  std::vector<std::shared_ptr<vk::VulkanState>> states_;
  std::shared_ptr<std::string> map_holder_;  // ResidentMapLease's slot
};

}  // namespace

namespace vk {

ResidentMapLease::ResidentMapLease(std::shared_ptr<std::string> holder_slot, const std::string& holder)
    : slot_(std::move(holder_slot)) {
  if (!slot_->empty())
    throw Error("vulkan rasterizer: " + holder + " cannot start while " + *slot_ + " holds the resident map");
  *slot_ = holder;
}

void ResidentMapLease::release() {
  if (slot_) slot_->clear();
  slot_.reset();
}

std::optional<RasterizerParts> device_loop_parts(Rasterizer& rasterizer) {
  auto* vulkan = dynamic_cast<VulkanRasterizer*>(&rasterizer);
  if (!vulkan) return std::nullopt;
  return vulkan->parts();
}

}  // namespace vk

void open_vulkan_device(const std::string& selector) { vk::Context::create(selector); }

std::unique_ptr<Rasterizer> make_vulkan_rasterizer(const std::string& device_selector) {
  return std::make_unique<VulkanRasterizer>(vk::Context::create(device_selector));
}

}  // namespace hierslam
