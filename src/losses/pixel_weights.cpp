#include <hierslam/error.h>
#include <hierslam/losses.h>

#include <cmath>
#include <string>

namespace hierslam {

namespace {

template <typename T>
void check_plane(const Image<T>& plane, int width, int height, const char* who,
                 const char* what) {
  if (plane.width != width || plane.height != height || plane.channels != 1)
    throw Error(std::string(who) + ": the " + what + " is " + std::to_string(plane.width) +
                "x" + std::to_string(plane.height) + "x" + std::to_string(plane.channels) +
                ", expected " + std::to_string(width) + "x" + std::to_string(height) + "x1");
}

}  // namespace

void PixelWeights::check(int width, int height, const char* who) const {
  if (mask_) check_plane(*mask_, width, height, who, "mask");
  if (weights_) {
    check_plane(*weights_, width, height, who, "weight image");
    for (float w : weights_->data)
      if (!std::isfinite(w) || w < 0)
        throw Error(std::string(who) + ": a pixel weight is negative, NaN or inf");
  }
}

double PixelWeights::total(int width, int height) const {
  const size_t n = static_cast<size_t>(width) * height;
  if (!mask_ && !weights_) return static_cast<double>(n);
  double sum = 0;
  for (size_t p = 0; p < n; ++p) sum += at(p);
  return sum;
}

}  // namespace hierslam
