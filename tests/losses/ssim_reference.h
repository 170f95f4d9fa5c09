#pragma once
// A direct, slow SSIM for the tests: for every output pixel, the full 11x11 window (weights
// exp(-(i^2 + j^2) / (2 * 1.5^2)), normalised over the 121 taps) summed in one double loop,
// no separable filtering. `valid` = false: every pixel, zeros outside the image (the loss);
// valid = true: only windows inside the image (pytorch_msssim). Returns the per-channel means
// of the SSIM map and of the cs map.
#include <hierslam/image.h>

#include <cmath>
#include <random>
#include <vector>

namespace hierslam::testing {

struct ReferenceSsim {
  std::vector<double> ssim, cs;  // per channel
  double mean_ssim() const {
    double s = 0;
    for (double v : ssim) s += v;
    return s / ssim.size();
  }
};

inline ReferenceSsim reference_ssim(const ImageF& x, const ImageF& y, bool valid = false) {
  const double C1 = 0.01 * 0.01, C2 = 0.03 * 0.03;
  double w[11][11], total = 0;
  for (int j = 0; j < 11; ++j)
    for (int i = 0; i < 11; ++i) total += w[j][i] = std::exp(-((i - 5) * (i - 5) + (j - 5) * (j - 5)) / 4.5);
  for (auto& row : w)
    for (double& v : row) v /= total;

  const int r = valid ? 0 : 5;  // output (u, v) uses inputs u - r + i, v - r + j
  const int out_w = x.width + 2 * r - 10, out_h = x.height + 2 * r - 10;
  ReferenceSsim out;
  for (int c = 0; c < x.channels; ++c) {
    double sum_ssim = 0, sum_cs = 0;
    for (int v = 0; v < out_h; ++v)
      for (int u = 0; u < out_w; ++u) {
        double mx = 0, my = 0, mxx = 0, myy = 0, mxy = 0;
        for (int j = 0; j < 11; ++j)
          for (int i = 0; i < 11; ++i) {
            const int xi = u - r + i, yi = v - r + j;
            if (xi < 0 || yi < 0 || xi >= x.width || yi >= x.height) continue;
            const double a = x.at(xi, yi, c), b = y.at(xi, yi, c);
            mx += w[j][i] * a;
            my += w[j][i] * b;
            mxx += w[j][i] * a * a;
            myy += w[j][i] * b * b;
            mxy += w[j][i] * a * b;
          }
        const double cs = (2 * (mxy - mx * my) + C2) / (mxx - mx * mx + myy - my * my + C2);
        sum_cs += cs;
        sum_ssim += (2 * mx * my + C1) / (mx * mx + my * my + C1) * cs;
      }
    out.ssim.push_back(sum_ssim / (double(out_w) * out_h));
    out.cs.push_back(sum_cs / (double(out_w) * out_h));
  }
  return out;
}

/// A W x H x C image of uniform random values in [lo, hi).
inline ImageF random_image(int w, int h, int c, unsigned seed, float lo = 0.f, float hi = 1.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  ImageF im(w, h, c);
  for (float& v : im.data) v = u(rng);
  return im;
}

}  // namespace hierslam::testing
