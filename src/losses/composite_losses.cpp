// The mapping colour loss and the depth L1: thin combinations of l1_loss and mean_ssim.
#include <hierslam/error.h>
#include <hierslam/losses.h>

#include <cmath>
#include <string>

namespace hierslam {

double mapping_color_loss(const ImageF& rendered, const ImageF& observed,
                          const PixelWeights& weights, ImageF* grad_rendered, double ssim_weight) {
  const double s = ssim_weight;
  ImageF grad_l1, grad_ssim;
  const double l1 = l1_loss(rendered, observed, Reduction::kMean, weights, grad_rendered ? &grad_l1 : nullptr);
  const double ssim = s > 0 ? mean_ssim(rendered, observed, weights, grad_rendered ? &grad_ssim : nullptr) : 1.0;
  if (grad_rendered) {
    // d/dx [(1 - s) L1 + s (1 - SSIM)] = (1 - s) dL1/dx - s dSSIM/dx
    *grad_rendered = std::move(grad_l1);
    const float a = float(1 - s), b = float(s);
    for (size_t i = 0; i < grad_rendered->data.size(); ++i)
      grad_rendered->data[i] = a * grad_rendered->data[i] - (s > 0 ? b * grad_ssim.data[i] : 0.f);
  }
  return (1 - s) * l1 + s * (1 - ssim);
}

double depth_l1_loss(const ImageF& rendered, const ImageF& observed, Reduction reduction,
                     const PixelWeights& weights, ImageF* grad_rendered) {
  if (observed.channels != 1 || rendered.channels != 1)
    throw Error("depth_l1_loss: depth images have one channel, got " +
                std::to_string(rendered.channels) + " and " + std::to_string(observed.channels));
  weights.check(observed.width, observed.height, "depth_l1_loss");
  // Fold "observed depth is valid" into the weights: w'_p = w_p where observed > 0, else 0.
  ImageF valid_weights(observed.width, observed.height, 1);
  for (size_t p = 0; p < observed.data.size(); ++p) {
    const float d = observed.data[p];
    valid_weights.data[p] = std::isfinite(d) && d > 0 ? static_cast<float>(weights.at(p)) : 0.f;
  }
  return l1_loss(rendered, observed, reduction, valid_weights, grad_rendered);
}

}  // namespace hierslam
