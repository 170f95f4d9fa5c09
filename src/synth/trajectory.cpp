#include "synth/trajectory.h"

#include <algorithm>
#include <cmath>

namespace hierslam::synth {

WavySignal WavySignal::random(SeededRandom& rng, double offset, const double (&amplitudes)[3],
                              const double (&min_period)[3], const double (&max_period)[3]) {
  WavySignal s;
  s.offset = offset;
  for (int i = 0; i < 3; ++i) {
    s.amplitude[i] = amplitudes[i];
    s.angular_frequency[i] = 2 * M_PI / rng.uniform(min_period[i], max_period[i]);
    s.phase[i] = rng.uniform(0, 2 * M_PI);
  }
  return s;
}

double WavySignal::at(double t) const {
  double v = offset + drift * t;
  for (int i = 0; i < 3; ++i) v += amplitude[i] * std::sin(angular_frequency[i] * t + phase[i]);
  return v;
}

Trajectory::Trajectory(const Room& room, uint64_t seed) {
  SeededRandom rng(hash_mix(seed, 0x7EA7));
  // Position: a slow wander over most of the camera region, a slower sway, and hand shake.
  // The three amplitudes sum to less than the half extent, so the path never leaves the region.
  const double m = Clearance::camera_wall_margin;
  const double half_x = std::max(0.0, room.size_x / 2 - m), half_y = std::max(0.0, room.size_y / 2 - m);
  const double min_p[3] = {1400, 350, 70}, max_p[3] = {2000, 550, 110};
  const auto position = [&](double centre, double half) {
    const double sway = std::min(0.2 * half, 0.25), shake = std::min(0.03, 0.05 * half);
    const double amp[3] = {std::max(0.0, half - sway - shake) * 0.95, sway, shake};
    return WavySignal::random(rng, centre, amp, min_p, max_p);
  };
  x_ = position(room.size_x / 2, half_x);
  y_ = position(room.size_y / 2, half_y);
  const double mid_z = 0.5 * (Clearance::camera_low + Clearance::camera_high);
  const double half_z = 0.5 * (Clearance::camera_high - Clearance::camera_low);
  const double amp_z[3] = {0.65 * half_z, 0.2 * half_z, 0.1 * half_z};
  z_ = WavySignal::random(rng, mid_z, amp_z, min_p, max_p);

  // Viewing direction: a slow turn (one revolution in ~1250 frames, either way) with a back
  // and forth on top; looking somewhat down so that furniture and floor fill the view.
  const double amp_yaw[3] = {0.5, 0.1, 0.012}, yaw_lo[3] = {550, 200, 60}, yaw_hi[3] = {750, 300, 90};
  yaw_ = WavySignal::random(rng, rng.uniform(0, 2 * M_PI), amp_yaw, yaw_lo, yaw_hi);
  yaw_.drift = (rng.chance(0.5) ? 1 : -1) * 2 * M_PI / rng.uniform(1100, 1400);
  const double amp_pitch[3] = {0.15, 0.05, 0.008}, pitch_lo[3] = {600, 180, 50}, pitch_hi[3] = {900, 260, 80};
  pitch_ = WavySignal::random(rng, -0.3, amp_pitch, pitch_lo, pitch_hi);
  const double amp_roll[3] = {0.04, 0.015, 0.004}, roll_lo[3] = {400, 150, 50}, roll_hi[3] = {600, 220, 80};
  roll_ = WavySignal::random(rng, 0, amp_roll, roll_lo, roll_hi);
}

Mat4 Trajectory::camera_to_world(double t) const {
  const Eigen::Vector3d position(x_.at(t), y_.at(t), z_.at(t));
  const double yaw = yaw_.at(t), pitch = pitch_.at(t), roll = roll_.at(t);
  // The camera looks at the target one metre ahead along (yaw, pitch), world z up.
  const Eigen::Vector3d forward(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                                std::sin(pitch));
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  // Roll: turn right and down about the viewing direction.
  const double c = std::cos(roll), s = std::sin(roll);
  Mat4 T = Mat4::Identity();
  T.block<3, 1>(0, 0) = c * right + s * down;
  T.block<3, 1>(0, 1) = -s * right + c * down;
  T.block<3, 1>(0, 2) = forward;
  T.block<3, 1>(0, 3) = position;
  return T;
}

}  // namespace hierslam::synth
