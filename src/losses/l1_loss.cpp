// L1 loss and its gradient.
#include <hierslam/error.h>
#include <hierslam/losses.h>

#include "core/image_checks.h"

#include <string>
#include <vector>

namespace hierslam {

double l1_loss(const ImageF& a, const ImageF& b, Reduction reduction,
               const PixelWeights& weights, ImageF* grad_a) {
  require_same_shape(a, b, "l1_loss");
  weights.check(a.width, a.height, "l1_loss");
  const int W = a.width, H = a.height, C = a.channels;

  // The mean divides by the number of weighted values, C * sum_p w_p.
  double scale = 1.0;
  if (reduction == Reduction::kMean) {
    const double count = C * weights.total(W, H);
    scale = count > 0 ? 1.0 / count : 0.0;
  }
  if (grad_a) *grad_a = ImageF(W, H, C);

  // One partial sum per row, added in row order afterwards: the same result for any thread count.
  std::vector<double> row_sum(H, 0.0);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    double s = 0;
    for (int x = 0; x < W; ++x) {
      const size_t p = static_cast<size_t>(y) * W + x;
      const double w = weights.at(p);
      if (w == 0) continue;  // leaves a zero gradient
      for (int c = 0; c < C; ++c) {
        const size_t i = p * C + c;
        const double d = double(a.data[i]) - double(b.data[i]);
        s += w * (d < 0 ? -d : d);
        // d|d|/da = sign(d), taken as 0 at d = 0 (as torch does); times the weight and scale.
        if (grad_a) grad_a->data[i] = static_cast<float>(w * scale * ((d > 0) - (d < 0)));
      }
    }
    row_sum[y] = s;
  }
  double sum = 0;
  for (double s : row_sum) sum += s;
  return sum * scale;
}

}  // namespace hierslam
