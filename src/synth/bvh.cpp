#include "synth/bvh.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hierslam::synth {
namespace {

constexpr int kLeafSize = 4;
constexpr double kLargeExtent = 1.5;  // metres: longer than this on two axes stays out of the tree

/// Entry distance of the ray into the box, or +infinity when it misses within (t_min, t_max).
double enter_box(const Aabb& b, const Vec3& origin, const Vec3& inv_dir, double t_min, double t_max) {
  for (int i = 0; i < 3; ++i) {
    double t0 = (b.lo[i] - origin[i]) * inv_dir[i], t1 = (b.hi[i] - origin[i]) * inv_dir[i];
    if (t0 > t1) std::swap(t0, t1);
    // NaN (origin on a slab plane of a flat direction) keeps the box: comparisons are false.
    if (t0 > t_min) t_min = t0;
    if (t1 < t_max) t_max = t1;
    if (t_min > t_max) return std::numeric_limits<double>::infinity();
  }
  return t_min;
}

}  // namespace

Bvh::Bvh(const std::vector<Primitive>& primitives) : primitives_(primitives) {
  boxes_.reserve(primitives.size());
  for (const auto& p : primitives) {
    boxes_.push_back(bounds(p));
    cos_yaw_.push_back(std::cos(p.yaw));
    sin_yaw_.push_back(std::sin(p.yaw));
  }
  for (size_t i = 0; i < primitives.size(); ++i) {
    const Vec3 extent = boxes_[i].hi - boxes_[i].lo;
    const int long_sides = (extent.array() > kLargeExtent).count();
    (long_sides >= 2 ? outside_ : order_).push_back(static_cast<int>(i));
  }
  nodes_.reserve(2 * order_.size() + 1);
  if (!order_.empty()) build(0, static_cast<int>(order_.size()));
}

int Bvh::build(int first, int count) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Aabb box, centres;
  for (int i = first; i < first + count; ++i) {
    box.grow(boxes_[order_[i]]);
    const Vec3 c = boxes_[order_[i]].centre();
    centres.grow({c, c});
  }
  nodes_[index].box = box;
  if (count <= kLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  // Median split along the axis where the centres spread most (ties broken by index, so the
  // tree is the same on every run).
  int axis = 0;
  const Vec3 spread = centres.hi - centres.lo;
  if (spread.y() > spread[axis]) axis = 1;
  if (spread.z() > spread[axis]) axis = 2;
  const int mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](int a, int b) {
                     const double ca = boxes_[a].centre()[axis], cb = boxes_[b].centre()[axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  const int left = build(first, mid - first);
  const int right = build(mid, first + count - mid);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

SceneHit Bvh::nearest(const Ray& ray, double t_min) const {
  SceneHit best;
  double t_best = std::numeric_limits<double>::infinity();
  for (const int k : outside_) {
    Hit h;
    if (intersect(primitives_[k], cos_yaw_[k], sin_yaw_[k], ray, t_min, t_best, h)) {
      t_best = h.t;
      best.hit = h;
      best.primitive = k;
    }
  }
  if (nodes_.empty()) return best;
  const Vec3 inv_dir = ray.direction.cwiseInverse();
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (enter_box(node.box, ray.origin, inv_dir, t_min, t_best) == std::numeric_limits<double>::infinity())
      continue;
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        Hit h;
        const int k = order_[i];
        if (intersect(primitives_[k], cos_yaw_[k], sin_yaw_[k], ray, t_min, t_best, h)) {
          t_best = h.t;
          best.hit = h;
          best.primitive = k;
        }
      }
      continue;
    }
    // Visit the nearer child first (pushed last) so that t_best shrinks early.
    const double tl = enter_box(nodes_[node.left].box, ray.origin, inv_dir, t_min, t_best);
    const double tr = enter_box(nodes_[node.right].box, ray.origin, inv_dir, t_min, t_best);
    if (tl <= tr) {
      stack[top++] = node.right;
      stack[top++] = node.left;
    } else {
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
  }
  return best;
}

}  // namespace hierslam::synth
