#pragma once
// The procedural room: built once from the class list and the seed, then only read.
#include <cstdint>
#include <vector>

#include <hierslam/class_list.h>

#include "synth/primitives.h"

namespace hierslam::synth {

/// The room's interior is [0, size_x] x [0, size_y] x [0, height], z up, floor at z = 0.
struct Room {
  double size_x = 6, size_y = 5, height = 2.8;
};

/// Clearances the scene and the trajectory agree on: the camera stays inside the room shrunk by
/// `camera_wall_margin` and between the two camera heights; nothing stands in the keep-out box
/// (the room shrunk by `keep_out_wall_margin`, from `keep_out_low` to `keep_out_high`), so the
/// camera is always at least ~0.3 m from any surface.
struct Clearance {
  static constexpr double camera_wall_margin = 1.1;
  static constexpr double camera_low = 1.35, camera_high = 1.65;
  static constexpr double keep_out_wall_margin = 0.8;
  static constexpr double keep_out_low = 1.2, keep_out_high = 2.05;
};

struct SceneLayout {
  Room room;
  std::vector<Primitive> primitives;  ///< room surfaces first, then the objects
};

/// `classes` as read_class_list gives them (void 0 among them is skipped). Deterministic in
/// (classes, seed). Every non-void class is carried by at least one primitive.
SceneLayout build_scene(const std::vector<ClassInfo>& classes, uint64_t seed);

}  // namespace hierslam::synth
