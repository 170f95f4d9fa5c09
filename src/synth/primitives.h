#pragma once
// The shapes the synthetic scene is made of and their ray intersections: boxes, cylinders and
// spheres, each turned about the vertical (world z) axis by a yaw angle. Everything is in double
// precision; rays need not be unit length (the ray caster uses camera-z-normalised directions so
// that the hit parameter t is the depth directly).
#include <Eigen/Core>

#include "synth/texture.h"

namespace hierslam::synth {

using Vec3 = Eigen::Vector3d;

enum class Shape { Box, Cylinder, Sphere };

struct Aabb {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  void grow(const Aabb& b) { lo = lo.cwiseMin(b.lo); hi = hi.cwiseMax(b.hi); }
  Vec3 centre() const { return 0.5 * (lo + hi); }
  /// True when the boxes share volume deeper than `slack` on every axis (touching is allowed).
  bool overlaps(const Aabb& b, double slack = 1e-3) const {
    for (int i = 0; i < 3; ++i)
      if (hi[i] - slack <= b.lo[i] || b.hi[i] - slack <= lo[i]) return false;
    return true;
  }
};

/// One solid piece of the scene. Its local frame is the world frame turned by `yaw` about z and
/// moved to `centre`: world = Rz(yaw) * local + centre.
struct Primitive {
  Shape shape = Shape::Box;
  Vec3 centre = Vec3::Zero();
  double yaw = 0;
  Vec3 half_size = Vec3::Constant(0.1);  ///< box: half extents along local x, y, z
  double radius = 0.1;                   ///< cylinder and sphere
  double half_length = 0.1;              ///< cylinder: half its length along `axis`
  int axis = 2;                          ///< cylinder: local axis it runs along (0 x, 1 y, 2 z)
  int class_id = 0;
  Material material;
};

struct Ray {
  Vec3 origin, direction;
};

struct Hit {
  double t = 0;                        ///< origin + t * direction is the hit point
  Vec3 local_point = Vec3::Zero();     ///< hit point in the primitive's local frame
  Vec3 local_normal = Vec3::UnitZ();   ///< outward unit normal, local frame
};

/// Nearest hit with t in (t_min, t_max), if any.
bool intersect(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit& hit);
/// The same with the primitive's cos(yaw) and sin(yaw) given (the BVH keeps them, so that a
/// ray does not pay two trigonometric calls per primitive it tests).
bool intersect(const Primitive& p, double cos_yaw, double sin_yaw, const Ray& ray, double t_min,
               double t_max, Hit& hit);
/// Signed distance from a world point to the primitive's surface (negative inside).
double signed_distance(const Primitive& p, const Vec3& world_point);
/// World-space bounding box.
Aabb bounds(const Primitive& p);
/// Local-to-world for directions (rotation by the yaw only).
Vec3 local_to_world_direction(const Primitive& p, const Vec3& local);

}  // namespace hierslam::synth
