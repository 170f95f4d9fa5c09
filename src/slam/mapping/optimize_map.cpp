// The mapping step's optimisation loop.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>

#include <hierslam/interrupt.h>

#include "slam/mapping/mapper.h"
#include "slam/mapping/window_visibility.h"
#include "slam/random.h"
#include "train/map_optimizer.h"
#include "train/semantic_term.h"

namespace hierslam::slam {

PruneThresholds prune_thresholds(const MappingConfig& config, double scene_radius) {
  // opacity < t  <=>  logit < log(t / (1 - t)); radius > f R  <=>  log radius > log(f R)
  const double t = config.prune_opacity;
  PruneThresholds p;
  p.max_opacity_logit = t > 0 ? float(std::log(t / (1 - t))) : -INFINITY;
  p.max_log_radius = float(std::log(config.prune_radius_factor * scene_radius));
  return p;
}

train::MapOptimizerSetup map_optimizer_setup(const MappingConfig& config, bool render_semantics) {
  train::MapOptimizerSetup setup;
  setup.raster.render_semantics = render_semantics;
  setup.loss = config.loss;
  setup.learning_rates = config.learning_rates;
  return setup;
}

namespace {

// The loop of optimize_map on `map` as it is. `origin` (may be null) holds an entry per
// Gaussian of `map`, and loses those that the prunes remove.
MappingStats optimize_views(GaussianMap& map, const std::vector<WindowView>& window,
                            Rasterizer& rasterizer, const MappingConfig& config,
                            double scene_radius, uint64_t seed, int frame_index,
                            SemanticTrainer* semantics, std::vector<size_t>* origin) {
  MappingStats stats;
  const bool render_semantics = semantics && map.semantic_dims() > 0;
  train::MapOptimizerSetup setup = map_optimizer_setup(config, render_semantics);
  // The semantic term: the trainer's hierarchical loss on the labelled views (on the device
  // where the optimizer computes it there: the labels go up once per view as class indices, F's
  // parameters and gradient each iteration).
  std::vector<const ImageI32*> labels;
  for (const WindowView& view : window) labels.push_back(&view.labels);
  std::unique_ptr<train::HierarchicalSemanticTerm> term;
  if (render_semantics) {
    // A fresh pixel set each iteration of each step (mapping.semantic_pixels), on every
    // semantic_every-th iteration.
    const uint64_t pixel_seed = Random(seed, uint64_t(frame_index), Random::kSemanticPixels).seed();
    term = std::make_unique<train::HierarchicalSemanticTerm>(*semantics, labels, config.loss.semantic,
                                                             config.semantic_pixels, pixel_seed,
                                                             config.semantic_every);
    setup.semantic = term.get();
  }
  std::unique_ptr<train::MapOptimizer> optimizer = train::make_map_optimizer(map, rasterizer, setup);
  stats.on_device = optimizer->on_device();
  for (const WindowView& view : window) optimizer->add_view(view.color, view.depth, view.camera);
  Random pick(seed, uint64_t(frame_index), Random::kMappingFrames);
  const PruneThresholds prune = prune_thresholds(config, scene_radius);

  for (int it = 0; it < config.iterations; ++it) {
    throw_if_interrupted();  // Ctrl-C stops within the iteration (interrupt.h)
    const size_t v = pick.below(window.size());
    const train::IterationLoss loss = optimizer->iterate(int(v));
    stats.final_loss = loss.total;
    if (term && term->applies_to(int(v)) && term->active(it)) stats.semantic_loss = loss.semantic;
    ++stats.iterations;

    if (std::find(config.prune_iterations.begin(), config.prune_iterations.end(), it) !=
        config.prune_iterations.end())
    {
      std::vector<unsigned char> removed;
      stats.pruned += optimizer->prune(prune.max_opacity_logit, prune.max_log_radius, origin ? &removed : nullptr);
      if (origin) {
        size_t kept = 0;
        for (size_t k = 0; k < origin->size(); ++k)
          if (!removed[k]) (*origin)[kept++] = (*origin)[k];
        origin->resize(kept);
      }
    }
  }
  optimizer->finish(map);
  return stats;
}

// The Gaussians of `map` flagged in `take`, in order, as a map of their own.
GaussianMap gather(const GaussianMap& map, const std::vector<unsigned char>& take) {
  std::vector<unsigned char> drop(take.size());
  for (size_t i = 0; i < take.size(); ++i) drop[i] = !take[i];
  GaussianMap part = map;
  part.remove_if(drop);
  return part;
}

}  // namespace

MappingStats optimize_map(GaussianMap& map, const std::vector<WindowView>& window,
                          Rasterizer& rasterizer, const MappingConfig& config,
                          double scene_radius, uint64_t seed, int frame_index,
                          SemanticTrainer* semantics, bool whole_map) {
  const auto t0 = std::chrono::steady_clock::now();
  if (window.empty() || map.empty()) return {};

  // Only the Gaussians the window sees (window_visibility.h): the others keep their values,
  // and meet the prune predicate at its first iteration exactly when they would at any.
  const std::vector<unsigned char> seen = whole_map ? std::vector<unsigned char>() : seen_by_window(map, window);
  const size_t seen_count = size_t(std::count(seen.begin(), seen.end(), 1));
  MappingStats stats;
  const size_t in_map = map.size();
  if (whole_map || seen_count == map.size()) {
    stats = optimize_views(map, window, rasterizer, config, scene_radius, seed, frame_index, semantics, nullptr);
  } else {
    GaussianMap part = gather(map, seen);
    std::vector<size_t> origin;  // part's Gaussian k is map's origin[k]
    origin.reserve(seen_count);
    for (size_t i = 0; i < seen.size(); ++i)
      if (seen[i]) origin.push_back(i);
    if (!part.empty())
      stats = optimize_views(part, window, rasterizer, config, scene_radius, seed, frame_index, semantics, &origin);
    else
      stats.iterations = config.iterations;  // of nothing: no Gaussian is in view
    // Back in place; removed: the seen ones the prunes took, and the unseen ones the predicate
    // takes, if a prune ran.
    const int D = map.semantic_dims();
    std::vector<unsigned char> removed(map.size(), 0);
    const bool pruned_any = std::any_of(config.prune_iterations.begin(), config.prune_iterations.end(),
                                        [&](int it) { return it >= 0 && it < stats.iterations; });
    if (pruned_any) {
      const PruneThresholds prune = prune_thresholds(config, scene_radius);
      removed = train::prune_flags(map, prune.max_opacity_logit, prune.max_log_radius);
    }
    for (size_t i = 0; i < seen.size(); ++i)
      if (seen[i]) removed[i] = 1;
    for (size_t k = 0; k < origin.size(); ++k) {
      const size_t i = origin[k];
      removed[i] = 0;
      std::copy_n(part.means() + 3 * k, 3, map.means() + 3 * i);
      std::copy_n(part.colors() + 3 * k, 3, map.colors() + 3 * i);
      map.log_radii()[i] = part.log_radii()[k];
      map.opacity_logits()[i] = part.opacity_logits()[k];
      std::copy_n(part.semantics() + size_t(D) * k, D, map.semantics() + size_t(D) * i);
    }
    const size_t unseen_pruned = map.remove_if(removed) - (seen_count - origin.size());
    stats.pruned += unseen_pruned;
  }
  stats.in_map = in_map;
  stats.in_view = whole_map ? in_map : seen_count;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

}  // namespace hierslam::slam
