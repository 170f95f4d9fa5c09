// The Vulkan map optimizer (device_map_optimizer.h).
#include "train/vulkan/device_map_optimizer.h"

#include <cmath>
#include <string>
#include <vector>

#include <hierslam/error.h>

#include "raster/input_checks.h"
#include "train/vulkan/compaction.h"
#include "train/vulkan/device_adam.h"
#include "raster/vulkan/device_quirks.h"
#include "train/vulkan/mapping_loss.h"
#include "train/vulkan/semantic_loss.h"

namespace hierslam::vk {
namespace {

using train::IterationLoss;
using train::MapOptimizerSetup;
using train::SemanticTermResult;
using train::TreeLossForm;

class DeviceMapOptimizer final : public train::MapOptimizer {
  // A view on the device.
  struct View {
    explicit View(std::shared_ptr<Context> ctx)
        : color(ctx, "view colour"), depth(ctx, "view depth"), targets(ctx, "view semantic targets") {}
    Buffer color, depth, targets;
    CameraBlock camera;
    uint32_t valid_depth = 0;  // pixels with depth > 0 and finite: the depth mean's divisor
    uint32_t counted = 0;      // pixels with a semantic target
    bool has_targets = false;
    // With a semantic pixel set (the term's pixel_sample): 1 where a pixel has a target, to
    // count each iteration's set on the host (the loss's divisor goes in before the batch runs).
    std::vector<uint8_t> labelled;
  };

 public:
  DeviceMapOptimizer(const RasterizerParts& parts, const GaussianMap& map, const MapOptimizerSetup& setup)
      : lease_(parts.map_holder, "a device map optimizer"), ctx_(parts.ctx), map_(parts.map),
        forward_(parts.forward), backward_(parts.backward),
        state_(std::make_shared<VulkanState>(parts.ctx, parts.map)), setup_(setup),
        loss_(parts.ctx), compaction_(parts.ctx), batch_(parts.ctx), grad_color_(parts.ctx, "mapping dL/dcolor"),
        grad_depth_(parts.ctx, "mapping dL/ddepth"), grad_semantics_(parts.ctx, "mapping dL/dsemantics"),
        loss_values_(parts.ctx, "mapping loss"), head_(parts.ctx, "semantic head F"), head_grad_(parts.ctx, "dL/dF"),
        sampled_targets_(parts.ctx, "sampled semantic targets") {
    map_->sync(map);
    // From here on the device copy runs ahead of every host copy: a sync() before finish()
    // (which the interface forbids) must then upload everything rather than trust the shadows.
    for (int k = 0; k < 5; ++k) map_->invalidate(k);
    DeviceAdamSettings as;
    as.beta1 = setup.moments.beta1;
    as.beta2 = setup.moments.beta2;
    as.eps = setup.moments.eps;
    const size_t N = map.size(), D = size_t(map.semantic_dims());
    const size_t sizes[5] = {3 * N, N, 3 * N, N, D * N};
    for (int k = 0; k < 5; ++k) {
      groups_[k] = std::make_unique<DeviceAdam>(parts.ctx, as);
      groups_[k]->reset(sizes[k]);
    }
    loss_values_.ensure(3 * sizeof(float));  // the mapping loss, then mean L_inter and L_cross
    tree_ = device_tree_form(setup.semantic);
    if (tree_) {
      const train::SemanticLossTables& tables = tree_->tables();
      if (tables.dims != map_->semantic_dims())
        throw Error("map optimizer: the semantic term's tree has D = " + std::to_string(tables.dims) +
                    ", the map " + std::to_string(map_->semantic_dims()));
      semantic_ = std::make_unique<SemanticLoss>(ctx_, tables);
      head_floats_ = size_t(tables.classes) * size_t(tables.dims + 1);
    }
  }

  int add_view(const ImageF& color, const ImageF& depth, const Camera& camera) override {
    auto v = std::make_unique<View>(ctx_);
    v->camera = camera_push(camera, setup_.raster);
    const int W = int(v->camera.size.x), H = int(v->camera.size.y);
    const std::string what = "map optimizer: view " + std::to_string(views_.size());
    raster::check_image_shape(color, W, H, 3, what + " colour");
    raster::check_image_shape(depth, W, H, 1, what + " depth");
    for (float d : depth.data) v->valid_depth += d > 0 && std::isfinite(d);
    v->color.ensure(color.data.size() * sizeof(float));
    v->color.upload(color.data.data(), color.data.size() * sizeof(float));
    v->depth.ensure(depth.data.size() * sizeof(float));
    v->depth.upload(depth.data.data(), depth.data.size() * sizeof(float));
    const int index = int(views_.size());
    if (tree_ && setup_.semantic->applies_to(index)) {
      // The view's class targets go up once, as indices into the tree's classes.
      size_t counted = 0;
      const ImageI32 targets = tree_->targets(index, &counted);
      raster::check_image_shape(targets, W, H, 1, what + " semantic targets");
      v->targets.ensure(targets.data.size() * sizeof(int32_t));
      v->targets.upload(targets.data.data(), targets.data.size() * sizeof(int32_t));
      v->counted = uint32_t(counted);
      v->has_targets = true;
      if (setup_.semantic->pixel_sample(0).pixels > 0) {
        v->labelled.resize(targets.data.size());
        for (size_t p = 0; p < targets.data.size(); ++p) v->labelled[p] = targets.data[p] >= 0;
      }
    }
    views_.push_back(std::move(v));
    return index;
  }

  IterationLoss iterate(int view) override {
    const IterationLoss loss = run(view);
    ++iteration_;
    return loss;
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
    compaction_.record_map(b, *map_);
    const uint32_t strides[5] = {3, 1, 3, 1, uint32_t(map_->semantic_dims())};
    for (int k = 0; k < 5; ++k) groups_[k]->compact(b, compaction_, strides[k]);
    b.submit_and_wait();
    return N - kept;
  }

  size_t size() const override { return map_->count(); }
  bool on_device() const override { return true; }

  void finish(GaussianMap& map) override {
    map_->download(map);
    lease_.release();
  }

 private:
  // The semantic term's tree form when the device computes it: everywhere, except on lavapipe
  // for embeddings wider than the register kernels (D > 128, e.g. the flat mode with
  // ScanNet's classes), where its wide kernels take about a second per hundred pixels while
  // the host form takes milliseconds and the round trip is a copy in the same memory. GPUs run
  // them.
  TreeLossForm* device_tree_form(train::SemanticTerm* term) const {
    if (!term || !term->tree_form()) return nullptr;
    if (quirks::limits_loops(ctx_->info()) && map_->semantic_dims() > SemanticLoss::kMaxRegisterDims) return nullptr;
    return term->tree_form();
  }

  // One iteration; the semantic term on the device (its tree form), on the host (its image
  // and gradient cross over), or none.
  IterationLoss run(int view) {
    View& v = view_at(view);
    VulkanState& s = *state_;
    s.camera = v.camera;
    RenderResult r;
    train::SemanticTerm* term = setup_.semantic;
    // The semantic channels only in the iterations and at the pixels of the semantic loss.
    const bool render_semantics = setup_.raster.render_semantics && (!term || term->active(iteration_));
    forward_.run(s, render_semantics, r, /*download_images=*/false,
                 term ? term->pixel_sample(iteration_) : SemanticPixelSample{});
    const int W = s.width, H = s.height;
    const bool semantic = term && s.semantics_rendered && term->applies_to(view);
    const bool device_semantic = semantic && tree_;

    DeviceGradInput in;
    in.color = &grad_color_;
    in.depth = &grad_depth_;
    IterationLoss out;
    if (semantic && !device_semantic) {
      ImageF rendered(W, H, s.D), grad;
      s.semantics.download(rendered.data.data(), rendered.data.size() * sizeof(float));
      out.semantic = term->host_loss(iteration_, view, rendered, &grad);
      raster::check_image_shape(grad, W, H, s.D, "map optimizer: the semantic term's gradient");
      grad_semantics_.ensure(grad.data.size() * sizeof(float));
      grad_semantics_.upload(grad.data.data(), grad.data.size() * sizeof(float));
      in.semantics = &grad_semantics_;
    }
    SemanticLossWeights weights;
    const Buffer* targets = &v.targets;
    uint32_t counted = v.counted;
    const bool sampled = device_semantic && !s.semantic_pixels.every_pixel();
    if (sampled) {  // the set's targets are drawn on the device; their count here
      counted = 0;
      for (size_t p = 0; p < v.labelled.size(); ++p)
        counted += v.labelled[p] && s.semantic_pixels.contains(uint32_t(p));
      targets = &sampled_targets_;
    }
    if (device_semantic) {
      weights = tree_->weights(iteration_);
      if (weights.cross != 0) {
        if (!tree_->head()) throw Error("map optimizer: a cross term without F's parameters");
        head_.ensure(head_floats_ * sizeof(float));
        head_.upload(tree_->head(), head_floats_ * sizeof(float));
      }
    }

    // One batch: the losses and their gradients, the backward stages, the Adam updates.
    Batch& b = batch_;
    loss_.record(b, s.color, s.depth, v.color, v.depth, W, H, v.valid_depth, setup_.loss, grad_color_,
                 grad_depth_, loss_values_, 0);
    if (sampled) semantic_->record_sampled_targets(b, v.targets, uint32_t(W) * uint32_t(H), s.semantic_pixels,
                                                   sampled_targets_);
    if (device_semantic) {
      head_.ensure(0);  // bound even when F is not read
      semantic_->record(b, s.semantics, *targets, counted, W, H, float(weights.inter), float(weights.cross),
                        head_, grad_semantics_, head_grad_, loss_values_, 1);
      in.semantics = &grad_semantics_;
    }
    backward_.record(b, s, in, setup_.raster);
    const DeviceGradients g = backward_.gradients();
    const size_t N = s.N, D = size_t(s.D);
    const MappingLearningRates& lr = setup_.learning_rates;
    groups_[0]->step(b, map_->means, g.means, 3 * N, lr.means);
    groups_[1]->step(b, map_->log_radii, g.log_radii, N, lr.log_radii);
    groups_[2]->step(b, map_->colors, g.colors, 3 * N, lr.colors);
    groups_[3]->step(b, map_->opacity_logits, g.opacity_logits, N, lr.opacity);
    // As the host loop: the semantic group steps whenever the channels were rendered.
    if (s.semantics_rendered) groups_[4]->step(b, map_->semantics, g.semantics, D * N, lr.semantics);
    b.submit_and_wait();
    float values[3] = {0, 0, 0};
    loss_values_.download(values, (device_semantic ? 3 : 1) * sizeof(float));
    if (device_semantic) {
      SemanticTermResult result;
      result.inter = values[1];
      result.cross = values[2];
      result.pixels = counted;
      if (weights.cross != 0) {
        result.head_grad.resize(head_floats_);
        head_grad_.download(result.head_grad.data(), head_floats_ * sizeof(float));
      }
      out.semantic = tree_->step(iteration_, result);
    }
    out.total = double(values[0]) + out.semantic;
    return out;
  }

  View& view_at(int view) {
    if (view < 0 || size_t(view) >= views_.size())
      throw Error("map optimizer: view " + std::to_string(view) + " of " + std::to_string(views_.size()));
    return *views_[size_t(view)];
  }

  ResidentMapLease lease_;  // first: taken before the resident map is touched
  std::shared_ptr<Context> ctx_;
  std::shared_ptr<DeviceMap> map_;
  ForwardPass& forward_;
  BackwardPass& backward_;
  std::shared_ptr<VulkanState> state_;
  MapOptimizerSetup setup_;
  MappingLoss loss_;
  Compaction compaction_;
  Batch batch_;
  std::unique_ptr<DeviceAdam> groups_[5];  // means, log_radii, colors, opacity_logits, semantics
  Buffer grad_color_, grad_depth_, grad_semantics_, loss_values_;
  // The semantic term on the device (its tree form): F's parameters up, its gradient down.
  TreeLossForm* tree_ = nullptr;
  std::unique_ptr<SemanticLoss> semantic_;
  Buffer head_, head_grad_;
  Buffer sampled_targets_;  // an iteration's targets on its semantic pixel set
  size_t head_floats_ = 0;
  std::vector<std::unique_ptr<View>> views_;
  int iteration_ = 0;  // iterations so far: the semantic term's schedule
};

}  // namespace

std::unique_ptr<train::MapOptimizer> make_device_map_optimizer(const RasterizerParts& parts, const GaussianMap& map,
                                                               const train::MapOptimizerSetup& setup) {
  return std::make_unique<DeviceMapOptimizer>(parts, map, setup);
}

}  // namespace hierslam::vk
