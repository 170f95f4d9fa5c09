// The tracking loss: masked L1 of depth and colour on pixels with valid observed depth whose
// rendered silhouette exceeds the threshold (the map explains them), and its gradient wrt
// the rendered depth and colour. The mask is held fixed for the gradient (as the reference).
#include <hierslam/error.h>
#include <hierslam/tracking.h>

#include <cmath>
#include <string>

namespace hierslam {

TrackingLoss tracking_loss(const RenderResult& render, const Frame& frame,
                           const TrackingConfig& config, RenderGradInput* grad) {
  const int W = render.color.width, H = render.color.height;
  if (frame.depth.width != W || frame.depth.height != H || frame.color.width != W ||
      frame.color.height != H)
    throw Error("tracking_loss: frame " + std::to_string(frame.index) + " is " +
                std::to_string(frame.depth.width) + "x" + std::to_string(frame.depth.height) +
                ", the render " + std::to_string(W) + "x" + std::to_string(H));
  if (grad) {
    grad->color = ImageF(W, H, 3, 0.f);
    grad->depth = ImageF(W, H, 1, 0.f);
    grad->silhouette = ImageF();
    grad->semantics = ImageF();
  }
  const float wd = float(config.depth_weight), wc = float(config.color_weight);
  const float threshold = float(config.silhouette_threshold);
  TrackingLoss out;
  double total = 0;  // summed in pixel order: deterministic
  for (size_t p = 0; p < render.depth.pixels(); ++p) {
    const float d_obs = frame.depth.data[p];
    if (!(d_obs > 0.f)) continue;
    ++out.valid_pixels;
    if (!(render.silhouette.data[p] > threshold)) continue;
    ++out.masked_pixels;
    const float dd = render.depth.data[p] - d_obs;
    double pixel = wd * std::abs(dd);
    if (grad) grad->depth.data[p] = dd > 0 ? wd : (dd < 0 ? -wd : 0.f);
    for (int c = 0; c < 3; ++c) {
      const float dc = render.color.data[3 * p + c] - frame.color.data[3 * p + c];
      pixel += wc * std::abs(dc);
      if (grad) grad->color.data[3 * p + c] = dc > 0 ? wc : (dc < 0 ? -wc : 0.f);
    }
    total += pixel;
  }
  out.value = total;
  return out;
}

Mat4 predict_constant_velocity(const Mat4& previous, const Mat4& last) {
  return se3_orthonormalize((last * se3_inverse(previous)) * last);
}

}  // namespace hierslam
