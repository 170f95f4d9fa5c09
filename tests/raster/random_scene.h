#pragma once
// Random small scenes for the rasterizer tests, in double (converted to float where needed),
// with the cases that break rasterizers: Gaussians behind the camera and across the near
// plane, on the image border, nearly opaque (alpha clamped), tiny (sub-pixel), and large.
#include <random>
#include <vector>

#include "raster/cpu/pipeline.h"

namespace hierslam::testing {

struct RandomScene {
  int semantic_dims = 0;
  std::vector<double> means, log_radii, colors, opacity_logits, semantics;
  cpu::CameraParams<double> cam;

  size_t size() const { return log_radii.size(); }
  cpu::GaussianView<double> view() const {
    return {size(), semantic_dims, means.data(), log_radii.data(), colors.data(),
            opacity_logits.data(), semantics.data()};
  }
};

inline RandomScene make_random_scene(unsigned seed, size_t n, int width, int height, int D) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  RandomScene s;
  s.semantic_dims = D;
  s.cam.width = width;
  s.cam.height = height;
  s.cam.fx = 0.8 * width;
  s.cam.fy = 0.8 * width;
  s.cam.cx = (width - 1) / 2.0 + 0.3;
  s.cam.cy = (height - 1) / 2.0 - 0.2;
  s.cam.near_plane = 0.05;
  // A pose that is not the identity, so the rotation enters every gradient.
  const double a = 0.2, b = -0.15;
  const double R[9] = {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)};
  const double Rx[9] = {1, 0, 0, 0, std::cos(b), -std::sin(b), 0, std::sin(b), std::cos(b)};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double v = 0;
      for (int k = 0; k < 3; ++k) v += Rx[3 * r + k] * R[3 * k + c];
      s.cam.R[3 * r + c] = v;
    }
  s.cam.t[0] = 0.1, s.cam.t[1] = -0.05, s.cam.t[2] = 0.3;

  for (size_t i = 0; i < n; ++i) {
    // Place in camera space, then map to the world with the inverse pose.
    const double kind = u01(rng);
    double z = 0.5 + 3.0 * u01(rng);
    double sx = (u01(rng) * 2.4 - 1.2), sy = (u01(rng) * 2.4 - 1.2);  // a little outside the view
    double log_r = std::log(0.01 + 0.06 * u01(rng));
    double logit = -2.0 + 5.0 * u01(rng);
    if (kind < 0.05) z = -0.5 - u01(rng);                   // behind the camera
    else if (kind < 0.08) z = 0.02 + 0.06 * u01(rng);       // around the near plane
    else if (kind < 0.16) sx = (u01(rng) < 0.5 ? -1 : 1) * (0.95 + 0.1 * u01(rng));  // border
    else if (kind < 0.26) logit = 5.0 + 3.0 * u01(rng);     // nearly opaque: alpha clamps
    else if (kind < 0.32) log_r = std::log(1e-4);           // tiny: only the dilation shows
    else if (kind < 0.36) log_r = std::log(0.3 + 0.3 * u01(rng));  // large
    else if (kind < 0.40) {  // beside the view, past the EWA guard band, its footprint reaching in
      sx = (sx < 0 ? -1 : 1) * (1.45 + std::abs(sx));
      log_r = std::log(0.15 + 0.1 * std::abs(sy)) + std::log(z);
    }
    const double xc = sx * z * (width / 2.0) / s.cam.fx, yc = sy * z * (height / 2.0) / s.cam.fy;
    const double pc[3] = {xc - s.cam.t[0], yc - s.cam.t[1], z - s.cam.t[2]};
    for (int r = 0; r < 3; ++r)  // p_w = R^T (p_c - t)
      s.means.push_back(s.cam.R[r] * pc[0] + s.cam.R[3 + r] * pc[1] + s.cam.R[6 + r] * pc[2]);
    s.log_radii.push_back(log_r);
    for (int c = 0; c < 3; ++c) s.colors.push_back(u01(rng));
    s.opacity_logits.push_back(logit);
    for (int d = 0; d < D; ++d) s.semantics.push_back(u01(rng));
  }
  return s;
}

/// The same scene in float.
struct FloatScene {
  int semantic_dims = 0;
  std::vector<float> means, log_radii, colors, opacity_logits, semantics;
  cpu::CameraParams<float> cam;
  explicit FloatScene(const RandomScene& s) : semantic_dims(s.semantic_dims) {
    const auto f = [](const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); };
    means = f(s.means), log_radii = f(s.log_radii), colors = f(s.colors);
    opacity_logits = f(s.opacity_logits), semantics = f(s.semantics);
    cam.fx = float(s.cam.fx), cam.fy = float(s.cam.fy), cam.cx = float(s.cam.cx), cam.cy = float(s.cam.cy);
    cam.width = s.cam.width, cam.height = s.cam.height, cam.near_plane = float(s.cam.near_plane);
    for (int k = 0; k < 9; ++k) cam.R[k] = float(s.cam.R[k]);
    for (int k = 0; k < 3; ++k) cam.t[k] = float(s.cam.t[k]);
  }
  cpu::GaussianView<float> view() const {
    return {log_radii.size(), semantic_dims, means.data(), log_radii.data(), colors.data(),
            opacity_logits.data(), semantics.data()};
  }
};

}  // namespace hierslam::testing
