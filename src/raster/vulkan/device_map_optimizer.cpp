// The Vulkan map optimizer (device_map_optimizer.h).
#include "raster/vulkan/device_map_optimizer.h"

#include <cmath>
#include <string>
#include <vector>

#include <hierslam/error.h>

#include "raster/input_checks.h"
#include "raster/vulkan/compaction.h"
#include "raster/vulkan/device_adam.h"
#include "raster/vulkan/device_quirks.h"
#include "raster/vulkan/mapping_loss.h"
#include "raster/vulkan/semantic_loss.h"

namespace hierslam::vk {
namespace {

class DeviceMapOptimizer final : public MapOptimizer {
  // A view on the device.
  struct View {
    explicit View(std::shared_ptr<Context> ctx)
        : color(ctx, "view colour"), depth(ctx, "view depth"), targets(ctx, "view semantic targets") {}
    Buffer color, depth, targets;
    CameraBlock camera;
    uint32_t valid_depth = 0;  // pixels with depth > 0 and finite: the depth mean's divisor
    uint32_t counted = 0;      // pixels with a semantic target
    bool has_targets = false;
  };

 public:
  DeviceMapOptimizer(const RasterizerParts& parts, const GaussianMap& map, const RasterSettings& settings,
                     const MapLossWeights& loss, const MapAdamSettings& adam)
      : ctx_(parts.ctx), map_(parts.map), forward_(parts.forward), backward_(parts.backward),
        state_(std::make_shared<VulkanState>(parts.ctx, parts.map)), settings_(settings), adam_(adam),
        loss_(parts.ctx), compaction_(parts.ctx), batch_(parts.ctx), grad_color_(parts.ctx, "mapping dL/dcolor"),
        grad_depth_(parts.ctx, "mapping dL/ddepth"), grad_semantics_(parts.ctx, "mapping dL/dsemantics"),
        loss_values_(parts.ctx, "mapping loss"), head_(parts.ctx, "semantic head F"), head_grad_(parts.ctx, "dL/dF") {
    weights_.depth = float(loss.depth);
    weights_.color = float(loss.color);
    weights_.ssim = float(loss.ssim);
    map_->sync(map);
    // From here on the device copy runs ahead of every host copy: a sync() before finish()
    // (which the interface forbids) must then upload everything rather than trust the shadows.
    for (int k = 0; k < 5; ++k) map_->invalidate(k);
    DeviceAdamSettings as;
    as.beta1 = adam.beta1;
    as.beta2 = adam.beta2;
    as.eps = adam.eps;
    const size_t N = map.size(), D = size_t(map.semantic_dims());
    const size_t sizes[5] = {3 * N, N, 3 * N, N, D * N};
    for (int k = 0; k < 5; ++k) {
      groups_[k] = std::make_unique<DeviceAdam>(parts.ctx, as);
      groups_[k]->reset(sizes[k]);
    }
    loss_values_.ensure(3 * sizeof(float));  // the mapping loss, then mean L_inter and L_cross
  }

  int add_view(const ImageF& color, const ImageF& depth, const Camera& camera) override {
    auto v = std::make_unique<View>(ctx_);
    v->camera = camera_push(camera, settings_);
    const int W = int(v->camera.size.x), H = int(v->camera.size.y);
    const std::string what = "map optimizer: view " + std::to_string(views_.size());
    raster::check_image_shape(color, W, H, 3, what + " colour");
    raster::check_image_shape(depth, W, H, 1, what + " depth");
    for (float d : depth.data) v->valid_depth += d > 0 && std::isfinite(d);
    v->color.ensure(color.data.size() * sizeof(float));
    v->color.upload(color.data.data(), color.data.size() * sizeof(float));
    v->depth.ensure(depth.data.size() * sizeof(float));
    v->depth.upload(depth.data.data(), depth.data.size() * sizeof(float));
    views_.push_back(std::move(v));
    return int(views_.size()) - 1;
  }

  double iterate(int view, const SemanticLossFn& semantic_loss) override {
    return run(view, semantic_loss, nullptr, nullptr);
  }

  // Except on lavapipe for embeddings wider than the register kernels (D > 128, e.g. the flat
  // mode with ScanNet's classes): its wide kernels take about a second per hundred pixels
  // there, where the host loss takes milliseconds and the round trip is a copy in the same
  // memory. GPUs run them.
  bool computes_semantic_loss() const override {
    return !(quirks::limits_loops(ctx_->info()) && map_->semantic_dims() > SemanticLoss::kMaxRegisterDims);
  }

  void set_semantic_loss(const SemanticLossTables& tables) override {
    if (tables.dims != map_->semantic_dims())
      throw Error("map optimizer: the semantic loss's tree has D = " + std::to_string(tables.dims) +
                  ", the map " + std::to_string(map_->semantic_dims()));
    semantic_ = std::make_unique<SemanticLoss>(ctx_, tables);
    head_floats_ = size_t(tables.classes) * size_t(tables.dims + 1);
  }

  void set_view_targets(int view, const ImageI32& targets, size_t counted) override {
    View& v = view_at(view);
    const int W = int(v.camera.size.x), H = int(v.camera.size.y);
    raster::check_image_shape(targets, W, H, 1, "map optimizer: view " + std::to_string(view) + " targets");
    v.targets.ensure(targets.data.size() * sizeof(int32_t));
    v.targets.upload(targets.data.data(), targets.data.size() * sizeof(int32_t));
    v.counted = uint32_t(counted);
    v.has_targets = true;
  }

  double iterate_with_semantics(int view, const SemanticTerm& term, SemanticTermResult* result) override {
    if (!semantic_) throw Error("map optimizer: iterate_with_semantics before set_semantic_loss");
    if (!view_at(view).has_targets)
      throw Error("map optimizer: view " + std::to_string(view) + " has no semantic targets");
    if (term.cross != 0 && !term.head) throw Error("map optimizer: a cross term without F's parameters");
    return run(view, {}, &term, result);
  }

  size_t prune(float max_opacity_logit, float max_log_radius, std::vector<unsigned char>* removed) override {
    const uint32_t N = uint32_t(map_->count());
    if (removed) removed->assign(N, 0);
    if (N == 0) return 0;
    const uint32_t kept = compaction_.select(map_->means, map_->log_radii, map_->opacity_logits, N,
                                             max_opacity_logit, max_log_radius);
    if (kept == N) return 0;
    if (removed) *removed = compaction_.removed_flags();
    Batch b(ctx_);
    map_->compact(b, compaction_);
    const uint32_t strides[5] = {3, 1, 3, 1, uint32_t(map_->semantic_dims())};
    for (int k = 0; k < 5; ++k) groups_[k]->compact(b, compaction_, strides[k]);
    b.submit_and_wait();
    return N - kept;
  }

  size_t size() const override { return map_->count(); }

  void finish(GaussianMap& map) override { map_->download(map); }

 private:
  // One iteration: the semantic term on the host through `host_semantic` (its image and
  // gradient cross over), on the device with `term`, or none.
  double run(int view, const SemanticLossFn& host_semantic, const SemanticTerm* term,
             SemanticTermResult* result) {
    const View& v = view_at(view);
    VulkanState& s = *state_;
    s.camera = v.camera;
    RenderResult r;
    forward_.run(s, settings_.render_semantics, r, /*download_images=*/false);
    const int W = s.width, H = s.height;

    DeviceGradInput in;
    in.color = &grad_color_;
    in.depth = &grad_depth_;
    double semantic = 0;
    if (host_semantic && s.semantics_rendered) {
      ImageF rendered(W, H, s.D), grad;
      s.semantics.download(rendered.data.data(), rendered.data.size() * sizeof(float));
      semantic = host_semantic(rendered, &grad);
      raster::check_image_shape(grad, W, H, s.D, "map optimizer: the semantic loss's gradient");
      grad_semantics_.ensure(grad.data.size() * sizeof(float));
      grad_semantics_.upload(grad.data.data(), grad.data.size() * sizeof(float));
      in.semantics = &grad_semantics_;
    }
    const bool device_semantic = term && s.semantics_rendered;
    if (device_semantic && term->cross != 0) {
      head_.ensure(head_floats_ * sizeof(float));
      head_.upload(term->head, head_floats_ * sizeof(float));
    }

    // One batch: the losses and their gradients, the backward stages, the Adam updates.
    Batch& b = batch_;
    loss_.record(b, s.color, s.depth, v.color, v.depth, W, H, v.valid_depth, weights_, grad_color_,
                 grad_depth_, loss_values_, 0);
    if (device_semantic) {
      head_.ensure(0);  // bound even when F is not read
      semantic_->record(b, s.semantics, v.targets, v.counted, W, H, float(term->inter), float(term->cross),
                        head_, grad_semantics_, head_grad_, loss_values_, 1);
      in.semantics = &grad_semantics_;
    }
    backward_.record(b, s, in, settings_);
    const DeviceGradients g = backward_.gradients();
    const size_t N = s.N, D = size_t(s.D);
    groups_[0]->step(b, map_->means, g.means, 3 * N, adam_.lr_means);
    groups_[1]->step(b, map_->log_radii, g.log_radii, N, adam_.lr_log_radii);
    groups_[2]->step(b, map_->colors, g.colors, 3 * N, adam_.lr_colors);
    groups_[3]->step(b, map_->opacity_logits, g.opacity_logits, N, adam_.lr_opacity);
    // As the host loop: the semantic group steps whenever the channels were rendered.
    if (s.semantics_rendered) groups_[4]->step(b, map_->semantics, g.semantics, D * N, adam_.lr_semantics);
    b.submit_and_wait();
    float values[3] = {0, 0, 0};
    loss_values_.download(values, (device_semantic ? 3 : 1) * sizeof(float));
    if (device_semantic) {
      semantic = term->inter * values[1] + term->cross * values[2];
      if (result) {
        result->inter = values[1];
        result->cross = values[2];
        result->pixels = v.counted;
        result->head_grad.clear();
        if (term->cross != 0) {
          result->head_grad.resize(head_floats_);
          head_grad_.download(result->head_grad.data(), head_floats_ * sizeof(float));
        }
      }
    }
    return double(values[0]) + semantic;
  }

  View& view_at(int view) {
    if (view < 0 || size_t(view) >= views_.size())
      throw Error("map optimizer: view " + std::to_string(view) + " of " + std::to_string(views_.size()));
    return *views_[size_t(view)];
  }

  std::shared_ptr<Context> ctx_;
  std::shared_ptr<DeviceMap> map_;
  ForwardPass& forward_;
  BackwardPass& backward_;
  std::shared_ptr<VulkanState> state_;
  RasterSettings settings_;
  MapAdamSettings adam_;
  MappingLossWeights weights_;
  MappingLoss loss_;
  Compaction compaction_;
  Batch batch_;
  std::unique_ptr<DeviceAdam> groups_[5];  // means, log_radii, colors, opacity_logits, semantics
  Buffer grad_color_, grad_depth_, grad_semantics_, loss_values_;
  // The semantic loss on the device (set_semantic_loss): F's parameters up, its gradient down.
  std::unique_ptr<SemanticLoss> semantic_;
  Buffer head_, head_grad_;
  size_t head_floats_ = 0;
  std::vector<std::unique_ptr<View>> views_;
};

}  // namespace

std::unique_ptr<MapOptimizer> make_device_map_optimizer(const RasterizerParts& parts, const GaussianMap& map,
                                                        const RasterSettings& settings,
                                                        const MapLossWeights& loss,
                                                        const MapAdamSettings& adam) {
  return std::make_unique<DeviceMapOptimizer>(parts, map, settings, loss, adam);
}

}  // namespace hierslam::vk
