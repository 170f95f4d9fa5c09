#pragma once
// Map optimisation over a set of views with fixed cameras: the loop of a mapping step, behind
// one interface with a host implementation (train/host/, any rasterizer) and a device one
// (train/vulkan/, the Vulkan backend's). make_map_optimizer() picks.
#include <memory>
#include <vector>

#include <hierslam/gaussian_map.h>
#include <hierslam/mapping_settings.h>
#include <hierslam/rasterizer.h>

#include "train/semantic_term.h"

namespace hierslam::train {

/// The mapping loss of one view (docs/method.md "Mapping"), with D the rendered depth, C the
/// colour:
///   depth * mean over valid-depth pixels |D - D_obs|
///   + color * ((1 - ssim) * mean |C - C_obs| + ssim * (1 - mean SSIM(C, C_obs)))
/// (valid depth: D_obs > 0 and finite; SSIM as losses.h's mean_ssim).
/// The moments of the Adam groups (optim::Adam's update); the step sizes are each group's.
struct MapAdamMoments {
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-15;
};

/// Everything a map optimizer is made with.
struct MapOptimizerSetup {
  RasterSettings raster;  ///< render_semantics: whether the semantic channels are rendered and stepped
  /// The loss; its `semantic` weight is the semantic term's to apply (HierarchicalSemanticTerm).
  MappingLossWeights loss;
  MappingLearningRates learning_rates;
  MapAdamMoments moments;
  /// The semantic term (null: none); it must outlive the optimizer.
  SemanticTerm* semantic = nullptr;
};

/// What one iteration's loss was made of.
struct IterationLoss {
  double total = 0;     ///< the mapping loss + the semantic term
  double semantic = 0;  ///< the semantic term's part (0 on a view it does not apply to)
};

/// Implementations keep what they can where the backend computes (the Vulkan one keeps the
/// views, the parameters, their gradients and Adam's moments on the device between
/// iterations, and sends nothing bigger than a few counters each iteration, unless the
/// semantic term runs on the host: its image and gradient then cross over). Iterations and
/// prunes act on the optimizer's own copy of the map; finish() writes it back.
class MapOptimizer {
 public:
  virtual ~MapOptimizer() = default;
  /// Adds a view the iterations may use (colour W x H x 3, depth W x H x 1 in metres, 0 or
  /// NaN where there is none, taken with `camera`); returns its index, counted from 0 (the
  /// semantic term's view index). The images must stay alive until finish() (the host
  /// optimizer reads them in place; a device one copies them).
  virtual int add_view(const ImageF& color, const ImageF& depth, const Camera& camera) = 0;
  /// One iteration on view `view`: render, loss and its gradient (with the semantic term when
  /// there is one and it applies to the view), backward, one Adam step of every group (the
  /// semantic group only when the setup renders semantics).
  virtual IterationLoss iterate(int view) = 0;
  /// Removes the Gaussians with opacity logit < max_opacity_logit, log radius >
  /// max_log_radius, or a mean (any coordinate) or log radius that is not finite, with their
  /// Adam moments, keeping the order of the others. Returns how many it removed; `removed`
  /// (may be null) gets a flag per Gaussian before the prune, 1 where it was removed.
  virtual size_t prune(float max_opacity_logit, float max_log_radius,
                       std::vector<unsigned char>* removed = nullptr) = 0;
  /// Gaussians in the optimizer's copy of the map.
  virtual size_t size() const = 0;
  /// Whether the iterations run on the rasterizer's device.
  virtual bool on_device() const = 0;
  /// Writes the optimised map into `map` (resized to size()).
  virtual void finish(GaussianMap& map) = 0;
};

/// The device optimizer of `rasterizer` (the Vulkan backend's) unless it has none or
/// HIERSLAM_HOST_LOOPS=1 (train/host_loops.h), else the host optimizer, which works on `map`
/// in place. `map` and `rasterizer` must outlive it; until finish() a device optimizer holds
/// the rasterizer's resident map, and the rasterizer refuses other work meanwhile.
std::unique_ptr<MapOptimizer> make_map_optimizer(GaussianMap& map, Rasterizer& rasterizer,
                                                 const MapOptimizerSetup& setup);

/// The host optimizer, whatever the rasterizer (the reference the device one is tested against).
std::unique_ptr<MapOptimizer> make_host_map_optimizer(GaussianMap& map, Rasterizer& rasterizer,
                                                      const MapOptimizerSetup& setup);

/// MapOptimizer::prune's predicate on `map`: a flag per Gaussian, 1 where it is removed.
std::vector<unsigned char> prune_flags(const GaussianMap& map, float max_opacity_logit, float max_log_radius);

}  // namespace hierslam::train
