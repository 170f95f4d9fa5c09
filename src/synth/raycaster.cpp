#include "synth/raycaster.h"

#include <algorithm>

namespace hierslam::synth {
namespace {

// One fixed light from above and to the side; surfaces facing away keep 60 % of their colour,
// so shading is mild and, being view-independent, the same surface looks the same from any
// pose (what photometric tracking assumes).
const Vec3 kLightDirection = Vec3(0.35, 0.55, 0.76).normalized();
constexpr double kAmbient = 0.6;

}  // namespace

SynthView cast_rays(const std::vector<Primitive>& primitives, const Bvh& bvh, const Intrinsics& k,
                    const Mat4& camera_to_world) {
  SynthView view;
  view.color = ImageF(k.width, k.height, 3, 0.f);
  view.depth = ImageF(k.width, k.height, 1, 0.f);
  view.labels = ImageI32(k.width, k.height, 1, 0);
  view.camera_to_world = camera_to_world;
  const Eigen::Matrix3d R = camera_to_world.block<3, 3>(0, 0);
  const Vec3 origin = camera_to_world.block<3, 1>(0, 3);

#pragma omp parallel for schedule(dynamic, 4)
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      // Camera-frame direction with z = 1: the hit parameter t is then the depth itself.
      const Vec3 d_camera((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Ray ray{origin, R * d_camera};
      const SceneHit hit = bvh.nearest(ray);
      if (hit.primitive < 0) continue;
      const Primitive& p = primitives[hit.primitive];
      const Vec3 normal = local_to_world_direction(p, hit.hit.local_normal);
      const double shade = kAmbient + (1 - kAmbient) * std::max(0.0, normal.dot(kLightDirection));
      const Vec3 colour = (shade * surface_colour(p.material, hit.hit.local_point, hit.hit.local_normal))
                              .cwiseMin(1.0);
      for (int c = 0; c < 3; ++c) view.color.at(u, v, c) = static_cast<float>(colour[c]);
      view.depth.at(u, v) = static_cast<float>(hit.hit.t);
      view.labels.at(u, v) = p.class_id;
    }
  }
  return view;
}

}  // namespace hierslam::synth
