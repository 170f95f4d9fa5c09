#pragma once
// Pinhole camera. Pixel (u, v) is centred at (u, v) (the OpenCV convention): a point
// (x, y, z) in the camera frame (x right, y down, z forward) lands at u = fx x / z + cx.
#include <hierslam/se3.h>

namespace hierslam {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  /// Intrinsics of the image resized by `factor` (0.5 halves each side), keeping pixel centres
  /// consistent: c' = (c + 0.5) * factor - 0.5.
  Intrinsics scaled(double factor) const;
  /// Intrinsics of the sub-image whose top-left pixel is (left, top).
  Intrinsics cropped(int left, int top, int new_width, int new_height) const;
  /// Positive focal lengths and image size, finite centre.
  bool valid() const;
};

struct Camera {
  Intrinsics intrinsics;
  Mat4 world_to_camera = Mat4::Identity();
};

}  // namespace hierslam
