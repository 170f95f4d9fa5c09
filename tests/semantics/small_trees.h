#pragma once
// Small hand-written trees for the semantics tests.
#include <hierslam/semantics.h>

#include <random>
#include <string>

namespace hierslam::testing {

/// A W x H x D embedding image of values uniform in [-2, 2].
inline ImageF random_semantics(int w, int h, int d, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  ImageF img(w, h, d);
  for (float& v : img.data) v = u(rng);
  return img;
}

/// Two top nodes: "a" (children a1, a2) and "b" (child b1). levels [2, 2], D = 4.
/// Classes: void 0 -> b1, 1 "x" -> a1, 5 "y" -> a2 (sparse ids).
inline ClassTree small_tree() {
  return ClassTree::build({{0, "a", 0, -1, 0}, {1, "b", 0, -1, 1}, {2, "a1", 1, 0, 0}, {3, "a2", 1, 0, 1},
                           {4, "b1", 1, 1, 0}},
                          {{0, "void", 4}, {1, "x", 2}, {5, "y", 3}}, {2, 2}, "small");
}

/// The path of the shipped trees.
inline std::string tree_path(const std::string& name) {
  return std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/" + name + ".json";
}

}  // namespace hierslam::testing
