// PSNR, depth L1 and the invalid-depth zeroing of the evaluation.
#include <hierslam/error.h>
#include <hierslam/evaluation.h>

#include "core/image_checks.h"

#include <cmath>
#include <limits>
#include <string>

namespace hierslam {

namespace {

bool valid_depth(float d) { return std::isfinite(d) && d > 0; }

}  // namespace

void zero_invalid_depth(ImageF& image, const ImageF& depth) {
  if (depth.width != image.width || depth.height != image.height || depth.channels != 1)
    throw Error("zero_invalid_depth: depth is " + shape_text(depth) + ", image " + shape_text(image) +
                " (expected depth " + std::to_string(image.width) + "x" +
                std::to_string(image.height) + "x1)");
  for (size_t p = 0; p < image.pixels(); ++p)
    if (!valid_depth(depth.data[p]))
      for (int c = 0; c < image.channels; ++c) image.data[p * image.channels + c] = 0.f;
}

double psnr(const ImageF& a, const ImageF& b) {
  require_same_shape(a, b, "psnr");
  double sum_sq = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const double d = double(a.data[i]) - double(b.data[i]);
    sum_sq += d * d;
  }
  const double mse = sum_sq / a.data.size();
  if (mse == 0) return std::numeric_limits<double>::infinity();
  return -10.0 * std::log10(mse);  // 20 log10(1 / sqrt(mse)) with peak 1
}

double depth_l1(const ImageF& rendered, const ImageF& observed) {
  if (rendered.width != observed.width || rendered.height != observed.height ||
      rendered.channels != 1 || observed.channels != 1)
    throw Error("depth_l1: depths must be W x H x 1 of one size, got " + shape_text(rendered) +
                " and " + shape_text(observed));
  double sum = 0;
  size_t count = 0;
  for (size_t p = 0; p < rendered.data.size(); ++p) {
    const float r = rendered.data[p], o = observed.data[p];
    if (!valid_depth(r) || !valid_depth(o)) continue;
    sum += std::abs(double(r) - double(o));
    ++count;
  }
  if (count == 0) throw Error("depth_l1: no pixel has valid rendered and observed depth");
  return sum / count;
}

std::string unscorable_reason(const ImageF& rendered, const ImageF& observed) {
  if (rendered.width != observed.width || rendered.height != observed.height ||
      rendered.channels != 1 || observed.channels != 1)
    throw Error("unscorable_reason: depths must be W x H x 1 of one size, got " + shape_text(rendered) +
                " and " + shape_text(observed));
  size_t observed_valid = 0, both = 0;
  for (size_t p = 0; p < observed.data.size(); ++p) {
    if (!valid_depth(observed.data[p])) continue;
    ++observed_valid;
    both += valid_depth(rendered.data[p]);
  }
  if (observed_valid == 0) return "the frame has no valid depth";
  if (both == 0)
    return "the render covers none of the frame's " + std::to_string(observed_valid) + " valid-depth pixels";
  return "";
}

}  // namespace hierslam
