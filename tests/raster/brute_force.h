#pragma once
// A brute-force reference rasterizer: every Gaussian against every pixel, in double, with the
// rules of the README written out again independently of the tiled pipeline (no tiles, no
// boxes, no sort keys). It also reports, per pixel, whether a threshold decision was marginal
// (so close to its threshold that float rounding may flip it).
#include <algorithm>
#include <cmath>
#include <vector>

#include "random_scene.h"

namespace hierslam::testing {

struct BruteForceImages {
  int width = 0, height = 0, D = 0;
  std::vector<double> color, depth, silhouette, semantics, final_T;
  std::vector<unsigned char> marginal;
};

inline BruteForceImages brute_force_render(const RandomScene& s) {
  const auto& cam = s.cam;
  const int W = cam.width, H = cam.height, D = s.semantic_dims;
  BruteForceImages out;
  out.width = W, out.height = H, out.D = D;
  out.color.assign(3 * W * H, 0), out.depth.assign(W * H, 0), out.silhouette.assign(W * H, 0);
  out.semantics.assign(size_t(D) * W * H, 0), out.final_T.assign(W * H, 1);
  out.marginal.assign(W * H, 0);

  struct Proj { double u, v, A, B, C, o, z; size_t index; };
  std::vector<Proj> visible;
  for (size_t i = 0; i < s.size(); ++i) {
    const double* m = &s.means[3 * i];
    double pc[3];
    for (int r = 0; r < 3; ++r)
      pc[r] = cam.R[3 * r] * m[0] + cam.R[3 * r + 1] * m[1] + cam.R[3 * r + 2] * m[2] + cam.t[r];
    if (!(pc[2] >= cam.near_plane)) continue;
    const double x = pc[0], y = pc[1], z = pc[2], r2 = std::exp(2 * s.log_radii[i]);
    // Sigma2D = r^2 J J^T + 0.3 I, J taken with x/z and y/z clamped to 1.3 x the image's
    // extent on each side of the principal point
    const double tx = std::clamp(x / z, -1.3 * (cam.cx + 0.5) / cam.fx, 1.3 * (W - 0.5 - cam.cx) / cam.fx);
    const double ty = std::clamp(y / z, -1.3 * (cam.cy + 0.5) / cam.fy, 1.3 * (H - 0.5 - cam.cy) / cam.fy);
    const double a = r2 * (cam.fx * cam.fx / (z * z)) * (1 + tx * tx) + 0.3;
    const double b = r2 * cam.fx * cam.fy * tx * ty / (z * z);
    const double c = r2 * (cam.fy * cam.fy / (z * z)) * (1 + ty * ty) + 0.3;
    const double det = a * c - b * b;
    visible.push_back({cam.fx * x / z + cam.cx, cam.fy * y / z + cam.cy, c / det, -b / det,
                       a / det, 1 / (1 + std::exp(-s.opacity_logits[i])), z, i});
  }
  // Front to back; equal depths (as float, like the sort keys) keep the index order.
  std::stable_sort(visible.begin(), visible.end(), [](const Proj& p, const Proj& q) {
    return float(p.z) < float(q.z);
  });

  for (int py = 0; py < H; ++py)
    for (int px = 0; px < W; ++px) {
      const int p = py * W + px;
      double T = 1;
      bool marginal = false;
      for (const Proj& g : visible) {
        const double dx = g.u - px, dy = g.v - py;
        const double power = 0.5 * (g.A * dx * dx + g.C * dy * dy) + g.B * dx * dy;
        if (std::abs(power - 4.5) < 1e-4) marginal = true;
        if (power > 4.5) continue;
        const double alpha = std::min(0.99, g.o * std::exp(-power));
        if (std::abs(alpha - 1.0 / 255) < 1e-5) marginal = true;
        if (alpha < 1.0 / 255) continue;
        const double next_T = T * (1 - alpha);
        if (std::abs(next_T - 1e-4) < 1e-7) marginal = true;
        if (next_T < 1e-4) break;
        const double w = alpha * T;
        for (int ch = 0; ch < 3; ++ch) out.color[3 * p + ch] += s.colors[3 * g.index + ch] * w;
        out.depth[p] += g.z * w;
        out.silhouette[p] += w;
        for (int d = 0; d < D; ++d) out.semantics[size_t(D) * p + d] += s.semantics[size_t(D) * g.index + d] * w;
        T = next_T;
      }
      out.final_T[p] = T;
      out.marginal[p] = marginal;
    }
  return out;
}

}  // namespace hierslam::testing
