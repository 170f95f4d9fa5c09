#pragma once
// Helpers shared by the synth tests.
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <hierslam/class_list.h>
#include <hierslam/synth.h>

#include "synth/scene.h"

namespace hierslam::testing {

inline int class_id_named(const std::vector<ClassInfo>& classes, const std::string& name) {
  for (const auto& c : classes)
    if (c.name == name) return c.id;
  return -1;
}

inline std::set<int> class_ids_in(const synth::SceneLayout& layout) {
  std::set<int> ids;
  for (const auto& p : layout.primitives) ids.insert(p.class_id);
  return ids;
}

/// A long list in the spirit of ScanNet's raw categories: furniture words, wall and ceiling
/// things and many plain names, `count` in all.
inline std::vector<ClassInfo> long_class_list(int count) {
  static const char* seeds[] = {"wall", "floor", "ceiling", "chair", "table", "door", "cabinet",
                                "bed", "sofa", "desk", "window", "bookshelf", "picture", "lamp",
                                "light switch", "ceiling light", "office chair", "coffee table",
                                "kitchen cabinets", "toilet", "sink", "rug", "pipe", "curtain"};
  std::vector<ClassInfo> classes{{0, "void"}};
  for (int i = 0; i < count; ++i) {
    std::string name = i < static_cast<int>(std::size(seeds)) ? seeds[i] : "thing " + std::to_string(i);
    if (i >= static_cast<int>(std::size(seeds)) && i % 7 == 0) name = "side table " + std::to_string(i);
    if (i >= static_cast<int>(std::size(seeds)) && i % 11 == 0) name = "poster " + std::to_string(i);
    classes.push_back({i + 1, name});
  }
  return classes;
}

/// Back-projects pixel (u, v) with its depth into the world.
inline Eigen::Vector3d back_project(const Intrinsics& k, const Mat4& camera_to_world, int u, int v,
                                    double depth) {
  const Eigen::Vector3d camera((u - k.cx) / k.fx * depth, (v - k.cy) / k.fy * depth, depth);
  return camera_to_world.block<3, 3>(0, 0) * camera + camera_to_world.block<3, 1>(0, 3);
}

}  // namespace hierslam::testing
