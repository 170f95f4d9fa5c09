#include "slam/tracking/frame_pyramid.h"

#include <algorithm>

#include <hierslam/error.h>

namespace hierslam::tracking {

Frame downscale_frame(const Frame& in) {
  const int W = in.depth.width, H = in.depth.height;
  if (in.color.width != W || in.color.height != H || in.color.channels != 3 || in.depth.channels != 1)
    throw Error("downscale_frame: colour and depth images of frame " + std::to_string(in.index) +
                " differ in size");
  Frame out;
  out.index = in.index;
  out.timestamp = in.timestamp;
  out.intrinsics = in.intrinsics.scaled(0.5);
  const int w = (W + 1) / 2, h = (H + 1) / 2;  // lround(W / 2), as Intrinsics::scaled
  out.intrinsics.width = w, out.intrinsics.height = h;
  out.color = ImageF(w, h, 3);
  out.depth = ImageF(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float rgb[3] = {0, 0, 0}, depth_sum = 0;
      int pixels = 0, valid = 0;
      for (int sy = 2 * y; sy < std::min(2 * y + 2, H); ++sy)
        for (int sx = 2 * x; sx < std::min(2 * x + 2, W); ++sx) {
          for (int c = 0; c < 3; ++c) rgb[c] += in.color.at(sx, sy, c);
          ++pixels;
          const float d = in.depth.at(sx, sy);
          if (d > 0.f) depth_sum += d, ++valid;
        }
      for (int c = 0; c < 3; ++c) out.color.at(x, y, c) = rgb[c] / float(pixels);
      out.depth.at(x, y) = valid ? depth_sum / float(valid) : 0.f;
    }
  return out;
}

std::vector<Frame> frame_pyramid(const Frame& frame, int extra_levels) {
  std::vector<Frame> levels;
  levels.push_back(frame);
  for (int l = 0; l < extra_levels; ++l) levels.push_back(downscale_frame(levels.back()));
  return levels;
}

}  // namespace hierslam::tracking
