#pragma once
// A small generated scene for the SLAM tests: a map seeded from frame 0 of a SynthScene at its
// ground-truth pose.
#include <hierslam/dataset.h>
#include <hierslam/map_init.h>
#include <hierslam/slam.h>
#include <hierslam/synth.h>

#include "slam/mapping/mapper.h"

namespace hierslam::testing {

/// The map of frame 0, with an opacity logit high enough that its silhouette passes the
/// tracking mask (a freshly seeded map has opacity 0.5 and is optimised first in SLAM).
inline GaussianMap seeded_map(const SynthScene& scene, float opacity_logit = 4.f) {
  const Frame f = scene.frame(0);
  GaussianMap map(0);
  add_gaussians_from_depth(map, f.color, f.depth, f.intrinsics, *f.gt_camera_to_world);
  for (size_t i = 0; i < map.size(); ++i) map.opacity_logits()[i] = opacity_logit;
  return map;
}

/// Frame 0's map after a long mapping step at its true pose, as SLAM builds it.
inline GaussianMap mapped_first_frame(const SynthScene& scene, Rasterizer& raster, int iterations = 200);

inline SynthScene small_scene(int width = 160, int height = 120, int frames = 40) {
  SynthOptions o;
  o.width = width, o.height = height, o.frames = frames, o.seed = 3;
  return SynthScene(o);
}

inline GaussianMap mapped_first_frame(const SynthScene& scene, Rasterizer& raster, int iterations) {
  GaussianMap map = seeded_map(scene, 0.f);
  const Frame f = scene.frame(0);
  MappingConfig mc;
  mc.iterations = iterations;
  std::vector<slam::WindowView> window{{f.color, f.depth, Camera{f.intrinsics, se3_inverse(*f.gt_camera_to_world)}}};
  slam::optimize_map(map, window, raster, mc, 2.0, 0, 0);
  return map;
}

}  // namespace hierslam::testing
