#pragma once
// Shape checks for images, shared by the layers that take pairs of images (losses, eval), so
// every one of them words the error the same way.
#include <string>

#include <hierslam/error.h>
#include <hierslam/image.h>

namespace hierslam {

/// "W x H x C" as "WxHxC".
template <typename T>
std::string shape_text(const Image<T>& im) {
  return std::to_string(im.width) + "x" + std::to_string(im.height) + "x" +
         std::to_string(im.channels);
}

/// Throws hierslam::Error naming `who` unless a and b are non-empty and of one shape.
template <typename T>
void require_same_shape(const Image<T>& a, const Image<T>& b, const char* who) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels || a.empty())
    throw Error(std::string(who) + ": the images must be non-empty and of one shape, got " +
                shape_text(a) + " and " + shape_text(b));
}

}  // namespace hierslam
