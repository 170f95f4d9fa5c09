// Mean SSIM and its gradient wrt the rendered image.
//
// Per channel, with G the 11x11 Gaussian filter ("same" size, zero padding) and products taken
// pixel by pixel:
//   mu_x = G x,  mu_y = G y,  m_xx = G (x x),  m_yy = G (y y),  m_xy = G (x y)
//   sigma_x^2 = m_xx - mu_x^2,  sigma_y^2 = m_yy - mu_y^2,  sigma_xy = m_xy - mu_x mu_y
//   A1 = 2 mu_x mu_y + C1      A2 = 2 sigma_xy + C2
//   B1 = mu_x^2 + mu_y^2 + C1  B2 = sigma_x^2 + sigma_y^2 + C2
//   S = A1 A2 / (B1 B2),  loss L = sum_p g_p S_p with g_p = w_p / (C sum w).
//
// Backward. S depends on x only through mu_x, m_xx and m_xy. Holding the other two fixed:
//   dS/dmu_x = dS/dA1 * 2 mu_y + dS/dA2 * (-2 mu_y) + dS/dB1 * 2 mu_x + dS/dB2 * (-2 mu_x)
//            = 2 mu_y (A2 - A1) / (B1 B2) + 2 mu_x S (1/B2 - 1/B1)
//   dS/dm_xx = dS/dB2 * 1 = -S / B2
//   dS/dm_xy = dS/dA2 * 2 = 2 A1 / (B1 B2)
// (using dS/dA1 = A2/(B1 B2), dS/dA2 = A1/(B1 B2), dS/dB1 = -S/B1, dS/dB2 = -S/B2, written
// without dividing by A1 or A2, which may be 0). Then, for a linear map u = G v the vector-
// Jacobian product is dL/dv = G^T dL/du = G dL/du (G is symmetric with zero padding), and for
// the pixel-wise products d(x x)/dx = 2 x, d(x y)/dx = y:
//   dL/dx = G (g dS/dmu_x) + 2 x G (g dS/dm_xx) + y G (g dS/dm_xy).
#include <hierslam/error.h>
#include <hierslam/losses.h>

#include "core/image_checks.h"

#include <string>
#include <vector>

#include "losses/gaussian_window.h"

namespace hierslam {

namespace {

constexpr double kC1 = 0.01 * 0.01;
constexpr double kC2 = 0.03 * 0.03;

}  // namespace

double mean_ssim(const ImageF& x_image, const ImageF& y_image, const PixelWeights& weights,
                 ImageF* grad_x) {
  using losses_detail::gaussian_filter_same;
  require_same_shape(x_image, y_image, "mean_ssim");
  weights.check(x_image.width, x_image.height, "mean_ssim");
  const int W = x_image.width, H = x_image.height, C = x_image.channels;
  const size_t n = static_cast<size_t>(W) * H;

  if (grad_x) *grad_x = ImageF(W, H, C);
  const double total_weight = C * weights.total(W, H);
  if (total_weight <= 0) return 1.0;  // nothing to compare

  // Planes of one channel, and the filtered statistics.
  std::vector<double> x(n), y(n), prod(n), scratch;
  std::vector<double> mu_x, mu_y, m_xx, m_yy, m_xy;
  // Gradient work: the three coefficient maps and their filtered versions.
  std::vector<double> a, b, c, Ga, Gb, Gc;
  if (grad_x) {
    a.resize(n);
    b.resize(n);
    c.resize(n);
  }
  // Sum of w_p S_p per (channel, row), added in a fixed order at the end.
  std::vector<double> row_sum(static_cast<size_t>(C) * H, 0.0);

  for (int ch = 0; ch < C; ++ch) {
    for (size_t p = 0; p < n; ++p) {
      x[p] = x_image.data[p * C + ch];
      y[p] = y_image.data[p * C + ch];
    }
    gaussian_filter_same(x, W, H, mu_x, scratch);
    gaussian_filter_same(y, W, H, mu_y, scratch);
    for (size_t p = 0; p < n; ++p) prod[p] = x[p] * x[p];
    gaussian_filter_same(prod, W, H, m_xx, scratch);
    for (size_t p = 0; p < n; ++p) prod[p] = y[p] * y[p];
    gaussian_filter_same(prod, W, H, m_yy, scratch);
    for (size_t p = 0; p < n; ++p) prod[p] = x[p] * y[p];
    gaussian_filter_same(prod, W, H, m_xy, scratch);

#pragma omp parallel for schedule(static)
    for (int row = 0; row < H; ++row) {
      double s_row = 0;
      for (int col = 0; col < W; ++col) {
        const size_t p = static_cast<size_t>(row) * W + col;
        const double mx = mu_x[p], my = mu_y[p];
        const double A1 = 2 * mx * my + kC1;
        const double A2 = 2 * (m_xy[p] - mx * my) + kC2;
        const double B1 = mx * mx + my * my + kC1;
        const double B2 = (m_xx[p] - mx * mx) + (m_yy[p] - my * my) + kC2;
        const double D = B1 * B2;
        const double S = A1 * A2 / D;
        const double w = weights.at(p);
        s_row += w * S;
        if (grad_x) {
          const double g = w / total_weight;  // dL/dS_p
          a[p] = g * (2 * my * (A2 - A1) / D + 2 * mx * S * (1 / B2 - 1 / B1));  // g dS/dmu_x
          b[p] = g * (-S / B2);                                                  // g dS/dm_xx
          c[p] = g * (2 * A1 / D);                                               // g dS/dm_xy
        }
      }
      row_sum[static_cast<size_t>(ch) * H + row] = s_row;
    }

    if (grad_x) {
      // Back through the filters: G^T = G.
      gaussian_filter_same(a, W, H, Ga, scratch);
      gaussian_filter_same(b, W, H, Gb, scratch);
      gaussian_filter_same(c, W, H, Gc, scratch);
      // Back through the pixel-wise products: d(x x)/dx = 2 x, d(x y)/dx = y.
#pragma omp parallel for schedule(static)
      for (int row = 0; row < H; ++row)
        for (int col = 0; col < W; ++col) {
          const size_t p = static_cast<size_t>(row) * W + col;
          grad_x->data[p * C + ch] = static_cast<float>(Ga[p] + 2 * x[p] * Gb[p] + y[p] * Gc[p]);
        }
    }
  }

  double sum = 0;
  for (double s : row_sum) sum += s;
  return sum / total_weight;
}

}  // namespace hierslam
