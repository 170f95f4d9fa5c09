#include "synth/primitives.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hierslam::synth {
namespace {

Vec3 world_to_local_direction(const Primitive& p, const Vec3& v) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z()};
}

// Slab test against the box [-h, h].
bool hit_box(const Vec3& h, const Vec3& o, const Vec3& d, double t_min, double t_max, Hit& hit) {
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int near_axis = 0;
  double near_sign = 1;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0) {
      if (o[i] < -h[i] || o[i] > h[i]) return false;
      continue;
    }
    const double inv = 1.0 / d[i];
    double t0 = (-h[i] - o[i]) * inv, t1 = (h[i] - o[i]) * inv;
    double sign = -1;  // entering through the -h face
    if (t0 > t1) {
      std::swap(t0, t1);
      sign = 1;
    }
    if (t0 > t_near) {
      t_near = t0;
      near_axis = i;
      near_sign = sign;
    }
    t_far = std::min(t_far, t1);
  }
  if (t_near > t_far || t_near <= t_min || t_near >= t_max) return false;  // no hit from outside
  hit.t = t_near;
  hit.local_point = o + t_near * d;
  hit.local_normal = Vec3::Zero();
  hit.local_normal[near_axis] = near_sign;
  return true;
}

bool hit_sphere(double r, const Vec3& o, const Vec3& d, double t_min, double t_max, Hit& hit) {
  const double a = d.squaredNorm(), b = o.dot(d), c = o.squaredNorm() - r * r;
  const double disc = b * b - a * c;
  if (disc < 0) return false;
  const double t = (-b - std::sqrt(disc)) / a;
  if (t <= t_min || t >= t_max) return false;
  hit.t = t;
  hit.local_point = o + t * d;
  hit.local_normal = hit.local_point / r;
  return true;
}

// Capped cylinder along local axis `a`, radius r, |axial| <= h.
bool hit_cylinder(int a, double r, double h, const Vec3& o, const Vec3& d, double t_min,
                  double t_max, Hit& hit) {
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  bool found = false;
  double best = t_max;
  // Side: the infinite cylinder's entry point, kept when within the caps.
  const double qa = d[b] * d[b] + d[c] * d[c];
  if (qa > 0) {
    const double qb = o[b] * d[b] + o[c] * d[c];
    const double qc = o[b] * o[b] + o[c] * o[c] - r * r;
    const double disc = qb * qb - qa * qc;
    if (disc >= 0) {
      const double t = (-qb - std::sqrt(disc)) / qa;
      const double axial = o[a] + t * d[a];
      if (t > t_min && t < best && std::abs(axial) <= h) {
        best = t;
        found = true;
        hit.local_point = o + t * d;
        hit.local_normal = Vec3::Zero();
        hit.local_normal[b] = hit.local_point[b] / r;
        hit.local_normal[c] = hit.local_point[c] / r;
      }
    }
  }
  // Caps: the plane facing the ray origin.
  if (d[a] != 0) {
    const double cap = o[a] > 0 ? h : -h;
    const double t = (cap - o[a]) / d[a];
    if (t > t_min && t < best) {
      const Vec3 q = o + t * d;
      if (q[b] * q[b] + q[c] * q[c] <= r * r) {
        best = t;
        found = true;
        hit.local_point = q;
        hit.local_normal = Vec3::Zero();
        hit.local_normal[a] = cap > 0 ? 1 : -1;
      }
    }
  }
  if (found) hit.t = best;
  return found;
}

double box_distance(const Vec3& h, const Vec3& q) {
  const Vec3 d = q.cwiseAbs() - h;
  return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
}

}  // namespace

Vec3 local_to_world_direction(const Primitive& p, const Vec3& v) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

bool intersect(const Primitive& p, const Ray& ray, double t_min, double t_max, Hit& hit) {
  return intersect(p, std::cos(p.yaw), std::sin(p.yaw), ray, t_min, t_max, hit);
}

bool intersect(const Primitive& p, double c, double s, const Ray& ray, double t_min, double t_max,
               Hit& hit) {
  const Vec3 r = ray.origin - p.centre;
  const Vec3 o(c * r.x() + s * r.y(), -s * r.x() + c * r.y(), r.z());
  const Vec3& v = ray.direction;
  const Vec3 d(c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z());
  switch (p.shape) {
    case Shape::Box: return hit_box(p.half_size, o, d, t_min, t_max, hit);
    case Shape::Sphere: return hit_sphere(p.radius, o, d, t_min, t_max, hit);
    case Shape::Cylinder: return hit_cylinder(p.axis, p.radius, p.half_length, o, d, t_min, t_max, hit);
  }
  return false;
}

double signed_distance(const Primitive& p, const Vec3& world_point) {
  const Vec3 q = world_to_local_direction(p, world_point - p.centre);
  switch (p.shape) {
    case Shape::Box: return box_distance(p.half_size, q);
    case Shape::Sphere: return q.norm() - p.radius;
    case Shape::Cylinder: {
      const int a = p.axis, b = (a + 1) % 3, c = (a + 2) % 3;
      const double radial = std::hypot(q[b], q[c]) - p.radius;
      const double axial = std::abs(q[a]) - p.half_length;
      return std::hypot(std::max(radial, 0.0), std::max(axial, 0.0)) +
             std::min(std::max(radial, axial), 0.0);
    }
  }
  return 0;
}

Aabb bounds(const Primitive& p) {
  Aabb box;
  if (p.shape == Shape::Sphere) {  // turning does not change a sphere's box
    box.lo = p.centre - Vec3::Constant(p.radius);
    box.hi = p.centre + Vec3::Constant(p.radius);
    return box;
  }
  Vec3 half = p.half_size;  // local half extents
  if (p.shape == Shape::Cylinder) {
    half = Vec3::Constant(p.radius);
    half[p.axis] = p.half_length;
  }
  // Half extents of the box turned by the yaw.
  const double c = std::abs(std::cos(p.yaw)), s = std::abs(std::sin(p.yaw));
  const Vec3 world_half(c * half.x() + s * half.y(), s * half.x() + c * half.y(), half.z());
  box.lo = p.centre - world_half;
  box.hi = p.centre + world_half;
  return box;
}

}  // namespace hierslam::synth
