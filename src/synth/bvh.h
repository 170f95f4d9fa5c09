#pragma once
// A bounding-volume hierarchy over the scene's primitives, so that a ray tests a handful of
// primitives instead of all of them (ScanNet's class list puts ~600 objects in the room).
// Primitives that are large in two directions (the walls, floor and ceiling) stay out of the
// tree: their boxes would cover every node. A ray tests them first, which also bounds the
// distance the tree search has to look.
#include <vector>

#include "synth/primitives.h"

namespace hierslam::synth {

struct SceneHit {
  Hit hit;
  int primitive = -1;  ///< index into the primitives the BVH was built over; -1 for no hit
};

class Bvh {
 public:
  /// Keeps a reference: `primitives` must outlive the BVH and stay unchanged.
  explicit Bvh(const std::vector<Primitive>& primitives);

  /// Nearest hit with t in (t_min, infinity).
  SceneHit nearest(const Ray& ray, double t_min = 1e-6) const;

 private:
  struct Node {
    Aabb box;
    int first = 0, count = 0;  ///< leaf: order_[first .. first + count); inner: count = 0
    int left = -1, right = -1;
  };
  int build(int first, int count);

  const std::vector<Primitive>& primitives_;
  std::vector<Aabb> boxes_;
  std::vector<double> cos_yaw_, sin_yaw_;
  std::vector<int> order_;     ///< primitives in the tree, leaf by leaf
  std::vector<int> outside_;   ///< the large primitives tested before the tree
  std::vector<Node> nodes_;
};

}  // namespace hierslam::synth
