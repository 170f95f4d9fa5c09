#pragma once
// The checks every backend makes of its inputs, so that bad input gets the same clear message
// whichever backend runs.
#include <sstream>
#include <string>

#include <hierslam/camera.h>
#include <hierslam/error.h>
#include <hierslam/image.h>
#include <hierslam/se3.h>

namespace hierslam::raster {

/// Valid intrinsics and a finite rigid world-to-camera pose, else hierslam::Error.
inline void check_camera(const Camera& camera) {
  const Intrinsics& k = camera.intrinsics;
  if (!k.valid())
    throw Error("rasterizer: invalid intrinsics (fx " + std::to_string(k.fx) + ", fy " +
                std::to_string(k.fy) + ", size " + std::to_string(k.width) + "x" +
                std::to_string(k.height) + ")");
  constexpr double kTolerance = 1e-4;  // is_valid_rigid's; the dataset readers project poses exactly
  if (!is_valid_rigid(camera.world_to_camera, kTolerance)) {
    std::ostringstream m;
    m << "rasterizer: the world-to-camera pose is not a finite rigid transform (error "
      << rigid_error(camera.world_to_camera) << ", tolerance " << kTolerance
      << "; poses read from files are projected by the dataset readers, so this one was made "
         "elsewhere):\n"
      << camera.world_to_camera;
    throw Error(m.str());
  }
}

/// `im` is w x h x channels, else hierslam::Error "<what> is AxBxC, expected WxHxC".
template <typename T>
void check_image_shape(const Image<T>& im, int w, int h, int channels, const std::string& what) {
  if (im.width != w || im.height != h || im.channels != channels)
    throw Error(what + " is " + std::to_string(im.width) + "x" + std::to_string(im.height) + "x" +
                std::to_string(im.channels) + ", expected " + std::to_string(w) + "x" +
                std::to_string(h) + "x" + std::to_string(channels));
}

/// An output gradient image is empty (zero) or w x h x channels, else hierslam::Error.
inline void check_grad_image(const ImageF& im, const char* name, int w, int h, int channels) {
  if (im.empty()) return;
  check_image_shape(im, w, h, channels, std::string("rasterizer backward: gradient image '") + name + "'");
}

}  // namespace hierslam::raster
