#pragma once
// The hand-held-like camera path: position and viewing direction are sums of a few slow sines
// with seed-chosen phases and periods, plus a slow turn so that the camera sweeps the room, and
// a little roll. At Replica's pace: about 0.5 to 1.5 cm and well under a degree per frame.
#include <cstdint>

#include <hierslam/se3.h>

#include "synth/random.h"
#include "synth/scene.h"

namespace hierslam::synth {

/// offset + drift * t + the sum of three sines (frame index t).
struct WavySignal {
  double offset = 0, drift = 0;
  double amplitude[3] = {0, 0, 0}, angular_frequency[3] = {0, 0, 0}, phase[3] = {0, 0, 0};

  /// Amplitudes as given; each period (frames) drawn from [min_period, max_period], each phase
  /// at random.
  static WavySignal random(SeededRandom& rng, double offset, const double (&amplitudes)[3],
                           const double (&min_period)[3], const double (&max_period)[3]);
  double at(double t) const;
};

class Trajectory {
 public:
  Trajectory(const Room& room, uint64_t seed);
  /// Camera-to-world pose at (possibly fractional) frame index t (camera x right, y down, z
  /// forward; world z up).
  Mat4 camera_to_world(double t) const;

 private:
  WavySignal x_, y_, z_, yaw_, pitch_, roll_;
};

}  // namespace hierslam::synth
