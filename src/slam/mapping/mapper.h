#pragma once
// Mapping: densify the map where a frame shows what it does not explain, then optimise the
// map over a window of frames with fixed poses.
#include <memory>
#include <vector>

#include <hierslam/rasterizer.h>
#include <hierslam/slam.h>

#include "slam/mapping/keyframes.h"
#include "train/map_optimizer.h"

namespace hierslam::slam {

/// Adds a Gaussian per valid-depth pixel of `frame` (seen from `world_to_camera`) where the
/// render's silhouette is below the threshold, or where the render lies behind the observed
/// depth by more than densify_depth_factor x the median depth error. Returns the number added.
/// With `label_tree` (mapping.semantic_init "labels"), the new embeddings start at the codes
/// of the frame's labels in that tree (add_gaussians_from_depth).
size_t densify(GaussianMap& map, const Frame& frame, const Mat4& world_to_camera,
               Rasterizer& rasterizer, const MappingConfig& config, uint64_t seed,
               const ClassTree* label_tree = nullptr);

/// One view of the mapping window.
struct WindowView {
  ImageF color, depth;
  Camera camera;
  ImageI32 labels;  // empty: no semantic loss on this view
};

struct MappingStats {
  int iterations = 0;
  bool on_device = false;  // the iterations ran on the rasterizer's device (train::MapOptimizer::on_device)
  size_t pruned = 0;
  size_t in_view = 0, in_map = 0;  // Gaussians optimised (those the window may see), of the map's
  double final_loss = 0;
  double semantic_loss = 0;
  double seconds = 0;
};

/// Runs config.iterations of Adam (re-created here, per-parameter learning rates) on the map,
/// each iteration on one view of `window` drawn at random, with the loss
///   loss.depth * mean depth L1 (valid depth) + loss.color * ((1 - s) L1 + s (1 - SSIM)),
/// pruning at the iterations listed in config.prune_iterations.
/// With `semantics`, each iteration also renders the semantic channels and adds
/// config.loss.semantic x L_sem on the view's labels (and trains F).
/// Only the Gaussians some view may see are optimised (window_visibility.h: the others would
/// not change); `whole_map` optimises all of them instead, the same result at more cost (the
/// reference of the tests).
MappingStats optimize_map(GaussianMap& map, const std::vector<WindowView>& window,
                          Rasterizer& rasterizer, const MappingConfig& config,
                          double scene_radius, uint64_t seed, int frame_index,
                          SemanticTrainer* semantics = nullptr, bool whole_map = false);

/// What a mapping step's map optimizer is made with (the semantic term aside): the loss
/// weights and step sizes of `config`.
train::MapOptimizerSetup map_optimizer_setup(const MappingConfig& config, bool render_semantics);

/// The prune predicate's thresholds: opacity logit below max_opacity_logit (opacity below
/// config.prune_opacity) or log radius above max_log_radius (radius above
/// config.prune_radius_factor x scene_radius).
struct PruneThresholds {
  float max_opacity_logit, max_log_radius;
};
PruneThresholds prune_thresholds(const MappingConfig& config, double scene_radius);

}  // namespace hierslam::slam
