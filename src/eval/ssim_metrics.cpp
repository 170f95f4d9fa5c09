// Single-scale SSIM (as the loss defines it) and MS-SSIM (as pytorch_msssim computes it).
//
// Both rest on the same per-channel statistics: with G the 11x11 Gaussian (sigma 1.5),
//   mu = G x, sigma_x^2 = G(x x) - mu_x^2, sigma_xy = G(x y) - mu_x mu_y,
//   cs   = (2 sigma_xy + C2) / (sigma_x^2 + sigma_y^2 + C2)
//   ssim = (2 mu_x mu_y + C1) / (mu_x^2 + mu_y^2 + C1) * cs.
// They differ in where the window may stand: anywhere, with zeros outside the image ("same",
// the loss's conv2d with padding 5), or only where it fits inside ("valid", pytorch_msssim's
// conv2d without padding). (losses/ssim_loss.cpp computes the "same" version with its
// gradient; this forward-only copy keeps eval on core alone, and the tests check they agree.)
#include <hierslam/error.h>
#include <hierslam/evaluation.h>

#include "core/image_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace hierslam {

namespace {

constexpr int kRadius = 5;  // 11 taps
constexpr double kSigma = 1.5;
constexpr double kC1 = 0.01 * 0.01;
constexpr double kC2 = 0.03 * 0.03;

enum class Window { kSame, kValid };

/// One channel, row-major doubles.
struct Plane {
  int width = 0, height = 0;
  std::vector<double> v;
  Plane() = default;
  Plane(int w, int h) : width(w), height(h), v(static_cast<size_t>(w) * h, 0.0) {}
  double& at(int x, int y) { return v[static_cast<size_t>(y) * width + x]; }
  double at(int x, int y) const { return v[static_cast<size_t>(y) * width + x]; }
};

const std::array<double, 2 * kRadius + 1>& window_weights() {
  static const std::array<double, 2 * kRadius + 1> g = [] {
    std::array<double, 2 * kRadius + 1> w{};
    double sum = 0;
    for (int k = -kRadius; k <= kRadius; ++k)
      sum += w[k + kRadius] = std::exp(-double(k * k) / (2 * kSigma * kSigma));
    for (double& x : w) x /= sum;
    return w;
  }();
  return g;
}

/// Separable Gaussian filter. Output pixel x uses the inputs x - pad .. x - pad + 10, with
/// pad = 5 ("same": the output has the input's size, inputs outside it are 0) or pad = 0
/// ("valid": the output is 10 smaller on each axis).
Plane gaussian_filter(const Plane& in, Window window) {
  const auto& g = window_weights();
  const int pad = window == Window::kSame ? kRadius : 0;
  const int out_w = in.width + 2 * pad - 2 * kRadius;
  const int out_h = in.height + 2 * pad - 2 * kRadius;
  Plane along_x(out_w, in.height), out(out_w, out_h);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < out_w; ++x) {
      double s = 0;
      for (int k = 0; k <= 2 * kRadius; ++k) {
        const int xi = x - pad + k;
        if (xi >= 0 && xi < in.width) s += g[k] * in.at(xi, y);
      }
      along_x.at(x, y) = s;
    }
#pragma omp parallel for schedule(static)
  for (int y = 0; y < out_h; ++y)
    for (int x = 0; x < out_w; ++x) {
      double s = 0;
      for (int k = 0; k <= 2 * kRadius; ++k) {
        const int yi = y - pad + k;
        if (yi >= 0 && yi < in.height) s += g[k] * along_x.at(x, yi);
      }
      out.at(x, y) = s;
    }
  return out;
}

Plane product(const Plane& a, const Plane& b) {
  Plane p(a.width, a.height);
  for (size_t i = 0; i < p.v.size(); ++i) p.v[i] = a.v[i] * b.v[i];
  return p;
}

/// Means of the SSIM map and of the cs map of one channel.
struct SsimTerms {
  double ssim = 0, cs = 0;
};

SsimTerms ssim_terms(const Plane& x, const Plane& y, Window window) {
  const Plane mu_x = gaussian_filter(x, window), mu_y = gaussian_filter(y, window);
  const Plane m_xx = gaussian_filter(product(x, x), window);
  const Plane m_yy = gaussian_filter(product(y, y), window);
  const Plane m_xy = gaussian_filter(product(x, y), window);
  // Row sums added in row order: deterministic for any thread count.
  std::vector<double> ssim_rows(mu_x.height, 0.0), cs_rows(mu_x.height, 0.0);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < mu_x.height; ++row) {
    double s_sum = 0, cs_sum = 0;
    for (int col = 0; col < mu_x.width; ++col) {
      const size_t p = static_cast<size_t>(row) * mu_x.width + col;
      const double mx = mu_x.v[p], my = mu_y.v[p];
      const double cs = (2 * (m_xy.v[p] - mx * my) + kC2) /
                        ((m_xx.v[p] - mx * mx) + (m_yy.v[p] - my * my) + kC2);
      cs_sum += cs;
      s_sum += (2 * mx * my + kC1) / (mx * mx + my * my + kC1) * cs;
    }
    ssim_rows[row] = s_sum;
    cs_rows[row] = cs_sum;
  }
  SsimTerms t;
  for (int row = 0; row < mu_x.height; ++row) {
    t.ssim += ssim_rows[row];
    t.cs += cs_rows[row];
  }
  const double n = static_cast<double>(mu_x.v.size());
  t.ssim /= n;
  t.cs /= n;
  return t;
}

/// 2x2 average pool as torch's avg_pool2d(kernel 2, padding = side % 2) does: an odd side is
/// padded with one zero on each side (so the pooled side is ceil(side / 2), and the window of
/// output i covers inputs 2i - 1 and 2i); every window divides by 4, padding included.
Plane average_pool_2x2(const Plane& in) {
  const int pad_x = in.width % 2, pad_y = in.height % 2;
  Plane out((in.width + 1) / 2, (in.height + 1) / 2);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      double s = 0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const int xi = 2 * x - pad_x + dx, yi = 2 * y - pad_y + dy;
          if (xi >= 0 && xi < in.width && yi >= 0 && yi < in.height) s += in.at(xi, yi);
        }
      out.at(x, y) = s / 4;
    }
  return out;
}

Plane channel(const ImageF& im, int c) {
  Plane p(im.width, im.height);
  for (size_t i = 0; i < p.v.size(); ++i) p.v[i] = im.data[i * im.channels + c];
  return p;
}

}  // namespace

double ssim(const ImageF& a, const ImageF& b) {
  require_same_shape(a, b, "ssim");
  double sum = 0;
  for (int c = 0; c < a.channels; ++c)
    sum += ssim_terms(channel(a, c), channel(b, c), Window::kSame).ssim;
  return sum / a.channels;  // every channel has the same number of pixels
}

double ms_ssim(const ImageF& a, const ImageF& b) {
  require_same_shape(a, b, "ms_ssim");
  static constexpr std::array<double, 5> kWeights = {0.0448, 0.2856, 0.3001, 0.2363, 0.1333};
  const int smaller_side = std::min(a.width, a.height);
  if (smaller_side <= 10)
    throw Error("ms_ssim: the smaller side is " + std::to_string(smaller_side) +
                " pixels; the 11x11 window needs at least 11");
  // Scales L: the most (up to 5) with smaller side > 10 * 2^(L-1), so that the side at the
  // last scale, ceil(side / 2^(L-1)), still holds a window. 161 pixels and up give 5.
  int levels = 1;
  while (levels < 5 && smaller_side > 10 * (1 << levels)) ++levels;
  // The standard weights sum to 1.0001 and pytorch_msssim uses them as they are; with fewer
  // scales the first `levels` are renormalised to sum 1.
  double weight_sum = 1;
  if (levels < 5) {
    weight_sum = 0;
    for (int s = 0; s < levels; ++s) weight_sum += kWeights[s];
  }

  double sum = 0;
  for (int c = 0; c < a.channels; ++c) {
    Plane x = channel(a, c), y = channel(b, c);
    double value = 1;
    for (int s = 0; s < levels; ++s) {
      const SsimTerms t = ssim_terms(x, y, Window::kValid);
      const bool last = s == levels - 1;
      // cs at every scale but the last, full SSIM at the last; clamped at 0 (torch.relu).
      const double term = std::max(0.0, last ? t.ssim : t.cs);
      value *= std::pow(term, kWeights[s] / weight_sum);
      if (!last) {
        x = average_pool_2x2(x);
        y = average_pool_2x2(y);
      }
    }
    sum += value;
  }
  return sum / a.channels;
}

}  // namespace hierslam
