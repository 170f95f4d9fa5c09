// The mapping step's optimisation loop.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>

#include <hierslam/interrupt.h>

#include "slam/host_loops.h"
#include "slam/mapping/host_map_optimizer.h"
#include "slam/mapping/mapper.h"
#include "slam/mapping/window_visibility.h"
#include "slam/random.h"

namespace hierslam::slam {

PruneThresholds prune_thresholds(const MappingConfig& config, double scene_radius) {
  // opacity < t  <=>  logit < log(t / (1 - t)); radius > f R  <=>  log radius > log(f R)
  const double t = config.prune_opacity;
  PruneThresholds p;
  p.max_opacity_logit = t > 0 ? float(std::log(t / (1 - t))) : -INFINITY;
  p.max_log_radius = float(std::log(config.prune_radius_factor * scene_radius));
  return p;
}

namespace {

// One iteration whose semantic term the optimizer computes: the trainer's weights and F in,
// F's gradient back into the trainer's Adam step (SemanticTrainer::mapping_iteration's order).
double iterate_with_optimizer_semantics(MapOptimizer& optimizer, SemanticTrainer& trainer, int iteration,
                                        double semantic_weight, int view, double* semantic_loss) {
  const SemanticLossWeights w = trainer.iteration_weights(iteration, semantic_weight);
  SemanticTerm term;
  term.inter = w.inter;
  term.cross = w.cross;
  term.head = trainer.head().parameters().data();  // W (K x D) then b (K)
  SemanticTermResult result;
  const double loss = optimizer.iterate_with_semantics(view, term, &result);
  *semantic_loss = w.inter * result.inter + w.cross * result.cross;
  if (w.cross != 0) {
    const auto KD = static_cast<std::ptrdiff_t>(trainer.head().classes()) * trainer.head().dims();
    LinearHead::Gradient grad;
    grad.weights.assign(result.head_grad.begin(), result.head_grad.begin() + KD);
    grad.bias.assign(result.head_grad.begin() + KD, result.head_grad.end());
    trainer.step_head(w, result.pixels, grad);
  }
  return loss;
}

}  // namespace

SemanticLossTables semantic_loss_tables(const ClassTree& tree) {
  SemanticLossTables t;
  t.dims = tree.dims();
  t.classes = tree.num_classes();
  for (int l = 0; l < tree.num_levels(); ++l) {
    t.level_offset.push_back(tree.level_offset(l));
    t.level_size.push_back(tree.level_size(l));
  }
  t.class_code.reserve(size_t(t.classes) * size_t(tree.num_levels()));
  for (int k = 0; k < t.classes; ++k)
    for (int c : tree.class_code(k)) t.class_code.push_back(c);
  return t;
}

std::unique_ptr<MapOptimizer> make_map_optimizer(GaussianMap& map, Rasterizer& rasterizer,
                                                 const MappingConfig& config, bool semantics,
                                                 bool* on_device) {
  RasterSettings settings;
  settings.render_semantics = semantics && map.semantic_dims() > 0;
  MapLossWeights loss;
  loss.depth = config.depth_weight;
  loss.color = config.color_weight;
  loss.ssim = config.ssim_weight;
  MapAdamSettings adam;
  adam.lr_means = config.lr_means;
  adam.lr_log_radii = config.lr_log_radii;
  adam.lr_colors = config.lr_colors;
  adam.lr_opacity = config.lr_opacity;
  adam.lr_semantics = config.lr_semantics;
  std::unique_ptr<MapOptimizer> device;
  if (!host_loops_forced()) device = rasterizer.device_map_optimizer(map, settings, loss, adam);
  if (on_device) *on_device = bool(device);
  if (device) return device;
  return make_host_map_optimizer(map, rasterizer, settings, loss, adam);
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
  std::unique_ptr<MapOptimizer> optimizer =
      make_map_optimizer(map, rasterizer, config, render_semantics, &stats.on_device);
  for (const WindowView& view : window) optimizer->add_view(view.color, view.depth, view.camera);
  // The semantic loss: computed by the optimizer where it can (on the device: the labels go
  // up once per view as class indices, F's parameters and gradient each iteration), else on
  // the host through a SemanticLossFn.
  const bool semantic_in_optimizer = render_semantics && optimizer->computes_semantic_loss();
  if (semantic_in_optimizer) {
    optimizer->set_semantic_loss(semantic_loss_tables(semantics->tree()));
    for (size_t v = 0; v < window.size(); ++v)
      if (!window[v].labels.empty()) {
        size_t counted = 0;
        const ImageI32 targets =
            semantic_targets(semantics->tree(), window[v].labels, semantics->settings().loss, nullptr, &counted);
        optimizer->set_view_targets(int(v), targets, counted);
      }
  }
  Random pick(seed, uint64_t(frame_index), Random::kMappingFrames);
  const PruneThresholds prune = prune_thresholds(config, scene_radius);

  for (int it = 0; it < config.iterations; ++it) {
    throw_if_interrupted();  // Ctrl-C stops within the iteration (interrupt.h)
    const size_t v = pick.below(window.size());
    const WindowView& view = window[v];
    const bool labelled = render_semantics && !view.labels.empty();
    if (labelled && semantic_in_optimizer) {
      stats.final_loss = iterate_with_optimizer_semantics(*optimizer, *semantics, it, config.semantic_weight,
                                                          int(v), &stats.semantic_loss);
    } else {
      SemanticLossFn semantic_loss;
      if (labelled)
        semantic_loss = [&](const ImageF& rendered, ImageF* grad) {
          const SemanticLossValue sem =
              semantics->mapping_iteration(it, rendered, view.labels, config.semantic_weight, grad);
          stats.semantic_loss = sem.total;
          return sem.total;
        };
      stats.final_loss = optimizer->iterate(int(v), semantic_loss);
    }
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
      removed = prune_flags(map, prune.max_opacity_logit, prune.max_log_radius);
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
