#include "synth/texture.h"

#include <algorithm>
#include <cmath>


namespace hierslam::synth {
namespace {

using Vec3 = Eigen::Vector3d;

/// A random value in [0, 1) for each lattice point: the coordinates folded in with large odd
/// multipliers, then one SplitMix64 finaliser to spread the bits.
double lattice_value(int64_t x, int64_t y, int64_t z, uint64_t seed) {
  uint64_t h = seed ^ (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull) ^
               (static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full) ^
               (static_cast<uint64_t>(z) * 0x165667B19E3779F9ull);
  h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
  h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
  h ^= h >> 31;
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double smooth(double t) { return t * t * (3 - 2 * t); }

double fract(double x) { return x - std::floor(x); }

/// Three octaves of value noise, in [0, 1].
double fractal_noise(const Vec3& p, uint64_t seed) {
  return 0.55 * value_noise(p, seed) + 0.3 * value_noise(2.03 * p, seed + 1) +
         0.15 * value_noise(4.11 * p, seed + 2);
}

/// Two coordinates across the face: for faces looking up or down the horizontal plane, for
/// upright faces the run along the face (x + y works for any yaw-aligned face) and the height.
void face_coordinates(const Vec3& p, const Vec3& n, double& u, double& v) {
  if (std::abs(n.z()) > 0.5) {
    u = p.x();
    v = p.y();
  } else {
    u = std::abs(n.x()) > std::abs(n.y()) ? p.y() : p.x();
    v = p.z();
  }
}

/// The pattern's weight of the accent colour, in [0, 1].
double pattern_weight(const Material& m, const Vec3& p, const Vec3& n) {
  const Vec3 q = p / m.scale;
  switch (m.pattern) {
    case Pattern::Checkers: {
      // Slightly softened edges so that the checkers do not alias into noise at a distance.
      const auto soft_square = [](double x) {
        return std::clamp(0.5 + 3.0 * std::sin(M_PI * x), 0.0, 1.0);
      };
      const double a = soft_square(q.x() + 1e-3), b = soft_square(q.y() + 2e-3),
                   c = soft_square(q.z() + 3e-3);
      return a + b + c - 2 * (a * b + b * c + a * c) + 4 * a * b * c;  // soft XOR of three
    }
    case Pattern::Stripes: {
      const double s = q.dot(m.stripe_direction) + 0.6 * fractal_noise(q * 0.5, m.seed);
      return 0.5 + 0.5 * std::sin(2 * M_PI * s);
    }
    case Pattern::Noise:
      return fractal_noise(q, m.seed);
    case Pattern::Bricks: {
      double u, v;
      face_coordinates(q, n, u, v);
      v *= 2;  // bricks are twice as wide as they are tall
      const double row = std::floor(v);
      u += 0.5 * (static_cast<int64_t>(row) & 1);  // every other row shifted by half a brick
      const double du = std::min(fract(u), 1 - fract(u)), dv = std::min(fract(v), 1 - fract(v));
      const double mortar = std::clamp((std::min(du, 2 * dv) - 0.03) * 25, 0.0, 1.0);
      const double brick_shade =
          lattice_value(static_cast<int64_t>(std::floor(u)), static_cast<int64_t>(row), 0, m.seed);
      return (1 - mortar) * 1.0 + mortar * 0.25 * brick_shade;
    }
    case Pattern::WoodGrain: {
      // Rings around the grain direction, distorted by noise.
      const Vec3 along = m.stripe_direction * q.dot(m.stripe_direction);
      const double ring = 2.5 * (q - along).norm() + 1.5 * fractal_noise(q * 0.7, m.seed);
      return std::pow(fract(ring), 3.0);
    }
  }
  return 0;
}

}  // namespace

double value_noise(const Vec3& p, uint64_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto x = static_cast<int64_t>(fx), y = static_cast<int64_t>(fy),
             z = static_cast<int64_t>(fz);
  const double tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  double corner[2][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) corner[i][j][k] = lattice_value(x + i, y + j, z + k, seed);
  const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double y0 = lerp(lerp(corner[0][0][0], corner[1][0][0], tx),
                         lerp(corner[0][1][0], corner[1][1][0], tx), ty);
  const double y1 = lerp(lerp(corner[0][0][1], corner[1][0][1], tx),
                         lerp(corner[0][1][1], corner[1][1][1], tx), ty);
  return lerp(y0, y1, tz);
}

Vec3 surface_colour(const Material& m, const Vec3& local_point, const Vec3& local_normal) {
  const double w = pattern_weight(m, local_point, local_normal);
  Vec3 colour = (1 - w) * m.base + w * m.accent;
  // Fine grain (about 2 cm) on every surface, whatever its pattern.
  const double grain = value_noise(local_point * 50.0, m.seed + 7);
  colour *= 0.88 + 0.24 * grain;
  return colour.cwiseMax(0.0).cwiseMin(1.0);
}

}  // namespace hierslam::synth
