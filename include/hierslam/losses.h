#pragma once
// Photometric and depth losses of tracking and mapping, each with its hand-written gradient.
//
// Images are hierslam::ImageF, W x H x C interleaved. Every function takes an optional
// `grad_*` output pointer: pass nullptr to skip the gradient (it then costs nothing); when
// given, the image is resized to the shape of the input and overwritten (not accumulated).
// The sums are taken in double precision, in a fixed order, so the results do not depend
// on the number of OpenMP threads. Shapes that do not match throw hierslam::Error.
//
// The constants follow the reference (SplaTAM / Hier-SLAM, docs/method.md):
//   tracking:  sum over masked pixels of 1.0 * |D - D_gt| + 0.5 * |C - C_gt|
//   mapping:   1.0 * mean depth L1 (valid depth) + 0.5 * (0.8 * L1 + 0.2 * (1 - SSIM)) colour
#include <cstddef>

#include <hierslam/image.h>

namespace hierslam {

/// Which pixels a loss counts, and how much. One weight per pixel, shared by all channels.
///
/// Holds a reference to the image it was made from: that image must outlive the PixelWeights
/// (passing a temporary straight into a loss call is fine).
class PixelWeights {
 public:
  /// Every pixel with weight 1.
  PixelWeights() = default;
  /// A W x H x 1 mask: pixels with mask != 0 count with weight 1, the others not at all.
  PixelWeights(const ImageU8& mask) : mask_(&mask) {}  // NOLINT: implicit on purpose
  /// W x H x 1 weights, each finite and >= 0.
  PixelWeights(const ImageF& weights) : weights_(&weights) {}  // NOLINT: implicit on purpose

  /// The weight of pixel index y * width + x.
  double at(size_t pixel) const {
    if (mask_) return mask_->data[pixel] != 0 ? 1.0 : 0.0;
    if (weights_) return weights_->data[pixel];
    return 1.0;
  }
  /// Throws hierslam::Error (naming `who`) unless the weights fit a width x height image and
  /// every float weight is finite and >= 0.
  void check(int width, int height, const char* who) const;
  /// Sum of the weights over a width x height image (width * height when unweighted).
  double total(int width, int height) const;

 private:
  const ImageU8* mask_ = nullptr;
  const ImageF* weights_ = nullptr;
};

/// How a per-pixel loss is reduced to one number.
enum class Reduction {
  kSum,   ///< sum over pixels and channels of w_p * loss
  kMean,  ///< the sum divided by C * sum_p w_p (the mean over masked values); 0 when no weight
};

/// L1 loss sum_p w_p sum_c |a - b|, or its mean (see Reduction).
///
/// grad_a: d loss / d a = w_p * sign(a - b) (divided as the loss is), 0 where a == b.
double l1_loss(const ImageF& a, const ImageF& b, Reduction reduction,
               const PixelWeights& weights = {}, ImageF* grad_a = nullptr);

/// Mean structural similarity of `x` (the render) against `y` (the observation), as the
/// 3D Gaussian splatting and SplaTAM references compute it for their loss:
///   11 x 11 Gaussian window (sigma 1.5, normalised), applied per channel as a "same"-size
///   convolution with zero padding (conv2d with padding 5), C1 = 0.01^2, C2 = 0.03^2,
///   SSIM map = (2 mu_x mu_y + C1)(2 sigma_xy + C2) / ((mu_x^2 + mu_y^2 + C1)(sigma_x^2 +
///   sigma_y^2 + C2)), averaged over pixels and channels.
/// With weights, the map is averaged with them (sum_p w_p S_pc / (C sum_p w_p)); the windows
/// still see every pixel. When the weights sum to 0 it returns 1 and a zero gradient.
///
/// grad_x: d (mean SSIM) / d x. Cost: 8 separable 11-tap filters per channel.
double mean_ssim(const ImageF& x, const ImageF& y, const PixelWeights& weights = {},
                 ImageF* grad_x = nullptr);

/// The mapping colour loss (1 - s) * mean L1 + s * (1 - mean SSIM) of `rendered` against
/// `observed`, s = `ssim_weight` (the reference's 0.2; it weighs the whole by 0.5 in the total,
/// a factor that is the caller's; s = 0 computes no SSIM). The weights apply to both terms.
/// grad_rendered: its gradient wrt `rendered`.
double mapping_color_loss(const ImageF& rendered, const ImageF& observed,
                          const PixelWeights& weights = {}, ImageF* grad_rendered = nullptr,
                          double ssim_weight = 0.2);

/// Depth L1 of `rendered` against `observed` (W x H x 1, metres) over the pixels with a valid
/// observation (observed > 0 and finite), each also weighted by `weights` (for tracking: the
/// silhouette > 0.99 mask). Tracking uses Reduction::kSum, mapping Reduction::kMean.
/// grad_rendered: its gradient wrt `rendered`, 0 at pixels without valid observed depth.
double depth_l1_loss(const ImageF& rendered, const ImageF& observed, Reduction reduction,
                     const PixelWeights& weights = {}, ImageF* grad_rendered = nullptr);

}  // namespace hierslam
