#include <hierslam/camera.h>

#include <cmath>

namespace hierslam {

Intrinsics Intrinsics::scaled(double factor) const {
  Intrinsics k = *this;
  k.fx = fx * factor;
  k.fy = fy * factor;
  // Pixel centres sit at integers: the edge of the image is at -0.5, so scale about it.
  k.cx = (cx + 0.5) * factor - 0.5;
  k.cy = (cy + 0.5) * factor - 0.5;
  k.width = static_cast<int>(std::lround(width * factor));
  k.height = static_cast<int>(std::lround(height * factor));
  return k;
}

Intrinsics Intrinsics::cropped(int left, int top, int new_width, int new_height) const {
  Intrinsics k = *this;
  k.cx = cx - left;
  k.cy = cy - top;
  k.width = new_width;
  k.height = new_height;
  return k;
}

bool Intrinsics::valid() const {
  return std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy) &&
         fx > 0 && fy > 0 && width > 0 && height > 0;
}

}  // namespace hierslam
