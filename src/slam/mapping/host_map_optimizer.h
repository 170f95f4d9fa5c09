#pragma once
// The mapping loop's iteration on the host: any rasterizer's forward and backward, the losses
// of src/losses and the Adam of src/optim. The reference every device optimizer is tested
// against, and the one a backend without its own (the CPU backend) uses.
#include <memory>
#include <vector>

#include <hierslam/rasterizer.h>

namespace hierslam::slam {

/// A MapOptimizer that works on `map` in place (finish() then only checks it is that map);
/// `map` and `rasterizer` must outlive it.
std::unique_ptr<MapOptimizer> make_host_map_optimizer(GaussianMap& map, Rasterizer& rasterizer,
                                                      const RasterSettings& settings,
                                                      const MapLossWeights& loss,
                                                      const MapAdamSettings& adam);

/// MapOptimizer::prune's predicate on `map`: a flag per Gaussian, 1 where it is removed.
std::vector<unsigned char> prune_flags(const GaussianMap& map, float max_opacity_logit, float max_log_radius);

}  // namespace hierslam::slam
