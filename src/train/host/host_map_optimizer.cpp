// The host map optimizer: the mapping iteration as src/losses and src/optim compute it, on any
// rasterizer's forward and backward. The reference every device optimizer is tested against,
// and the one a backend without its own (the CPU backend) uses.
#include "train/map_optimizer.h"

#include <cmath>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/losses.h>

#include "optim/adam.h"

namespace hierslam::train {
namespace {

// One Adam per parameter group, as the reference's per-parameter learning rates.
struct GroupAdams {
  optim::Adam means, log_radii, colors, opacity, semantics;

  GroupAdams(const GaussianMap& map, const MapAdamMoments& a)
      : means(settings_of(a)), log_radii(settings_of(a)), colors(settings_of(a)),
        opacity(settings_of(a)), semantics(settings_of(a)) {
    const size_t n = map.size();
    means.reset(3 * n);
    log_radii.reset(n);
    colors.reset(3 * n);
    opacity.reset(n);
    semantics.reset(size_t(map.semantic_dims()) * n);
  }
  static optim::AdamSettings settings_of(const MapAdamMoments& a) {
    optim::AdamSettings s;
    s.beta1 = a.beta1;
    s.beta2 = a.beta2;
    s.eps = a.eps;
    return s;
  }

  void step(GaussianMap& map, const MapGradients& g, const MappingLearningRates& lr) {
    const size_t n = map.size();
    means.step(map.means(), g.means.data(), 3 * n, lr.means);
    log_radii.step(map.log_radii(), g.log_radii.data(), n, lr.log_radii);
    colors.step(map.colors(), g.colors.data(), 3 * n, lr.colors);
    opacity.step(map.opacity_logits(), g.opacity_logits.data(), n, lr.opacity);
    if (map.semantic_dims() && !g.semantics.empty())
      semantics.step(map.semantics(), g.semantics.data(), size_t(map.semantic_dims()) * n,
                     lr.semantics);
  }

  void remove_if(const std::vector<unsigned char>& flags, int D) {
    means.remove_if(flags, 3);
    log_radii.remove_if(flags, 1);
    colors.remove_if(flags, 3);
    opacity.remove_if(flags, 1);
    semantics.remove_if(flags, size_t(D));
  }
};

class HostMapOptimizer final : public MapOptimizer {
 public:
  HostMapOptimizer(GaussianMap& map, Rasterizer& rasterizer, const MapOptimizerSetup& setup)
      : map_(map), rasterizer_(rasterizer), setup_(setup), groups_(map, setup.moments) {}

  int add_view(const ImageF& color, const ImageF& depth, const Camera& camera) override {
    views_.push_back({&color, &depth, camera});
    return int(views_.size()) - 1;
  }

  IterationLoss iterate(int view) override {
    if (view < 0 || size_t(view) >= views_.size())
      throw Error("map optimizer: view " + std::to_string(view) + " of " + std::to_string(views_.size()));
    const View& v = views_[size_t(view)];
    const MappingLossWeights& w = setup_.loss;
    // The semantic channels only in the iterations and at the pixels of the semantic loss.
    RasterSettings raster = setup_.raster;
    if (setup_.semantic) {
      raster.render_semantics = raster.render_semantics && setup_.semantic->active(iteration_);
      raster.semantic_pixels = setup_.semantic->pixel_sample(iteration_);
    }
    const RenderResult r = rasterizer_.forward(map_, v.camera, raster);
    RenderGradInput grad;
    const double depth_loss = depth_l1_loss(r.depth, *v.depth, Reduction::kMean, {}, &grad.depth);
    const double color_loss = mapping_color_loss(r.color, *v.color, {}, &grad.color, w.ssim);
    for (float& g : grad.depth.data) g *= float(w.depth);
    for (float& g : grad.color.data) g *= float(w.color);
    IterationLoss loss;
    loss.total = w.depth * depth_loss + w.color * color_loss;
    if (setup_.semantic && setup_.semantic->applies_to(view) && !r.semantics.empty()) {
      loss.semantic = setup_.semantic->host_loss(iteration_, view, r.semantics, &grad.semantics);
      loss.total += loss.semantic;
    }
    const MapGradients g = rasterizer_.backward(map_, v.camera, raster, r, grad);
    groups_.step(map_, g, setup_.learning_rates);
    ++iteration_;
    return loss;
  }

  size_t prune(float max_opacity_logit, float max_log_radius, std::vector<unsigned char>* removed) override {
    std::vector<unsigned char> flags = prune_flags(map_, max_opacity_logit, max_log_radius);
    const size_t count = map_.remove_if(flags);
    if (count) groups_.remove_if(flags, map_.semantic_dims());
    if (removed) *removed = std::move(flags);
    return count;
  }

  size_t size() const override { return map_.size(); }
  bool on_device() const override { return false; }

  void finish(GaussianMap& map) override {
    if (&map != &map_) throw Error("host map optimizer: finish() on another map than it optimised");
  }

 private:
  struct View {
    const ImageF* color;
    const ImageF* depth;
    Camera camera;
  };
  GaussianMap& map_;
  Rasterizer& rasterizer_;
  MapOptimizerSetup setup_;
  GroupAdams groups_;
  int iteration_ = 0;  // iterations so far: the semantic term's schedule
  std::vector<View> views_;
};

}  // namespace

std::vector<unsigned char> prune_flags(const GaussianMap& map, float max_opacity_logit, float max_log_radius) {
  std::vector<unsigned char> flags(map.size(), 0);
  for (size_t i = 0; i < map.size(); ++i)
    flags[i] = map.opacity_logits()[i] < max_opacity_logit || map.log_radii()[i] > max_log_radius ||
               !std::isfinite(map.means()[3 * i]) || !std::isfinite(map.means()[3 * i + 1]) ||
               !std::isfinite(map.means()[3 * i + 2]) || !std::isfinite(map.log_radii()[i]);
  return flags;
}

std::unique_ptr<MapOptimizer> make_host_map_optimizer(GaussianMap& map, Rasterizer& rasterizer,
                                                      const MapOptimizerSetup& setup) {
  return std::make_unique<HostMapOptimizer>(map, rasterizer, setup);
}

}  // namespace hierslam::train
