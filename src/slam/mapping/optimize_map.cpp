// The mapping step's optimisation loop.
#include <chrono>
#include <algorithm>
#include <cmath>

#include <hierslam/losses.h>

#include "optim/adam.h"
#include "slam/mapping/mapper.h"
#include "slam/random.h"

namespace hierslam::slam {
namespace {

// One Adam per parameter group, as the reference's per-parameter learning rates.
struct MapOptimizer {
  optim::Adam means, log_radii, colors, opacity, semantics;

  explicit MapOptimizer(const GaussianMap& map) {
    const size_t n = map.size();
    means.reset(3 * n);
    log_radii.reset(n);
    colors.reset(3 * n);
    opacity.reset(n);
    semantics.reset(size_t(map.semantic_dims()) * n);
  }

  void step(GaussianMap& map, const MapGradients& g, const MappingConfig& c) {
    const size_t n = map.size();
    means.step(map.means(), g.means.data(), 3 * n, c.lr_means);
    log_radii.step(map.log_radii(), g.log_radii.data(), n, c.lr_log_radii);
    colors.step(map.colors(), g.colors.data(), 3 * n, c.lr_colors);
    opacity.step(map.opacity_logits(), g.opacity_logits.data(), n, c.lr_opacity);
    if (map.semantic_dims() && !g.semantics.empty())
      semantics.step(map.semantics(), g.semantics.data(), size_t(map.semantic_dims()) * n,
                     c.lr_semantics);
  }

  void remove_if(const std::vector<unsigned char>& flags, int D) {
    means.remove_if(flags, 3);
    log_radii.remove_if(flags, 1);
    colors.remove_if(flags, 3);
    opacity.remove_if(flags, 1);
    semantics.remove_if(flags, size_t(D));
  }
};

// (1 - s) * mean L1 + s * (1 - SSIM) and its gradient (the reference's s is 0.2).
double color_l1_ssim_loss(const ImageF& rendered, const ImageF& observed, double s, ImageF* grad) {
  ImageF g_l1, g_ssim;
  const double l1 = l1_loss(rendered, observed, Reduction::kMean, {}, &g_l1);
  const double ssim = s > 0 ? mean_ssim(rendered, observed, {}, &g_ssim) : 1.0;
  *grad = std::move(g_l1);
  const float a = float(1 - s), b = float(s);
  for (size_t i = 0; i < grad->data.size(); ++i)
    grad->data[i] = a * grad->data[i] - (s > 0 ? b * g_ssim.data[i] : 0.f);
  return (1 - s) * l1 + s * (1 - ssim);
}

}  // namespace

std::vector<unsigned char> prune_flags(const GaussianMap& map, const MappingConfig& config,
                                       double scene_radius) {
  // opacity < t  <=>  logit < log(t / (1 - t)); radius > f R  <=>  log radius > log(f R)
  const double t = config.prune_opacity;
  const float max_logit = t > 0 ? float(std::log(t / (1 - t))) : -INFINITY;
  const float max_log_radius = float(std::log(config.prune_radius_factor * scene_radius));
  std::vector<unsigned char> flags(map.size(), 0);
  for (size_t i = 0; i < map.size(); ++i)
    flags[i] = map.opacity_logits()[i] < max_logit || map.log_radii()[i] > max_log_radius ||
               !std::isfinite(map.means()[3 * i]) || !std::isfinite(map.log_radii()[i]);
  return flags;
}

MappingStats optimize_map(GaussianMap& map, const std::vector<WindowView>& window,
                          Rasterizer& rasterizer, const MappingConfig& config,
                          double scene_radius, uint64_t seed, int frame_index,
                          SemanticTrainer* semantics) {
  const auto t0 = std::chrono::steady_clock::now();
  MappingStats stats;
  if (window.empty() || map.empty()) return stats;
  MapOptimizer adam(map);
  Random pick(seed, uint64_t(frame_index), Random::kMappingFrames);
  RasterSettings settings;
  settings.render_semantics = semantics && map.semantic_dims() > 0;

  for (int it = 0; it < config.iterations; ++it) {
    const WindowView& view = window[pick.below(window.size())];
    const RenderResult r = rasterizer.forward(map, view.camera, settings);
    RenderGradInput grad;
    const double depth_loss =
        depth_l1_loss(r.depth, view.depth, Reduction::kMean, {}, &grad.depth);
    const double color_loss = color_l1_ssim_loss(r.color, view.color, config.ssim_weight, &grad.color);
    for (float& v : grad.depth.data) v *= float(config.depth_weight);
    for (float& v : grad.color.data) v *= float(config.color_weight);
    stats.final_loss = config.depth_weight * depth_loss + config.color_weight * color_loss;
    if (settings.render_semantics && !view.labels.empty()) {
      const SemanticLossValue sem = semantics->mapping_iteration(
          it, r.semantics, view.labels, config.semantic_weight, &grad.semantics);
      stats.semantic_loss = sem.total;
      stats.final_loss += sem.total;
    }

    const MapGradients g = rasterizer.backward(map, view.camera, settings, r, grad);
    adam.step(map, g, config);
    ++stats.iterations;

    if (std::find(config.prune_iterations.begin(), config.prune_iterations.end(), it) !=
        config.prune_iterations.end()) {
      const auto flags = prune_flags(map, config, scene_radius);
      const size_t removed = map.remove_if(flags);
      if (removed) adam.remove_if(flags, map.semantic_dims());
      stats.pruned += removed;
    }
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

}  // namespace hierslam::slam
