// Densification before a mapping step (the reference's "add new Gaussians" rule).
#include <algorithm>
#include <cmath>
#include <vector>

#include <hierslam/map_init.h>

#include "slam/mapping/mapper.h"

namespace hierslam::slam {

size_t densify(GaussianMap& map, const Frame& frame, const Mat4& world_to_camera,
               Rasterizer& rasterizer, const MappingConfig& config, uint64_t seed,
               const ClassTree* label_tree) {
  RasterSettings settings;
  settings.render_semantics = false;
  const RenderResult r = rasterizer.forward(map, Camera{frame.intrinsics, world_to_camera}, settings);
  const size_t n = frame.depth.pixels();
  // |D - D_obs| where the observation is valid, 0 elsewhere; the median runs over all pixels,
  // as the reference's torch.median over the masked error image does.
  std::vector<float> error(n, 0.f);
  for (size_t p = 0; p < n; ++p)
    if (frame.depth.data[p] > 0.f) error[p] = std::abs(r.depth.data[p] - frame.depth.data[p]);
  std::vector<float> sorted = error;
  const size_t mid = (n - 1) / 2;  // torch.median takes the lower middle
  std::nth_element(sorted.begin(), sorted.begin() + mid, sorted.end());
  const float median = n ? sorted[mid] : 0.f;

  ImageU8 mask(frame.depth.width, frame.depth.height, 1, 0);
  for (size_t p = 0; p < n; ++p) {
    if (!(frame.depth.data[p] > 0.f)) continue;
    const bool unseen = r.silhouette.data[p] < float(config.densify_silhouette);
    const bool behind = r.depth.data[p] > frame.depth.data[p] &&
                        error[p] > float(config.densify_depth_factor) * median;
    mask.data[p] = unseen || behind;
  }
  return add_gaussians_from_depth(map, frame.color, frame.depth, frame.intrinsics,
                                  se3_inverse(world_to_camera), &mask, seed,
                                  label_tree ? &frame.labels : nullptr, label_tree);
}

}  // namespace hierslam::slam
