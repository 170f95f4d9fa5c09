#pragma once
// Procedural surface colours. Every surface gets a base colour, a second colour and a pattern
// evaluated in the object's own coordinates, plus a fine value-noise grain on top, so that no
// surface is a flat colour and RGB-D tracking has gradients everywhere.
#include <cstdint>

#include <Eigen/Core>

namespace hierslam::synth {

enum class Pattern { Checkers, Stripes, Noise, Bricks, WoodGrain };

struct Material {
  Eigen::Vector3d base = Eigen::Vector3d::Constant(0.5);    ///< linear RGB in [0, 1]
  Eigen::Vector3d accent = Eigen::Vector3d::Constant(0.3);  ///< the pattern's other colour
  Pattern pattern = Pattern::Noise;
  double scale = 0.1;                                       ///< pattern period, metres
  Eigen::Vector3d stripe_direction = Eigen::Vector3d::UnitX();  ///< stripes and wood grain
  uint64_t seed = 0;                                        ///< decorrelates the noise of objects
};

/// Value noise in [0, 1]: random values on the integer lattice, smoothly interpolated.
double value_noise(const Eigen::Vector3d& p, uint64_t seed);

/// Colour in [0, 1] of the material at `local_point` (metres, the object's frame), on a face
/// whose local outward normal is `local_normal`. Shading is applied by the ray caster.
Eigen::Vector3d surface_colour(const Material& m, const Eigen::Vector3d& local_point,
                               const Eigen::Vector3d& local_normal);

}  // namespace hierslam::synth
