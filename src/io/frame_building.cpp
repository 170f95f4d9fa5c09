// Turning the images as stored into a Frame: crop, resize, convert.
#include "io/dataset_common.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace hierslam::io {
namespace {

cv::Mat crop_and_resize(const cv::Mat& image, int crop_edge, cv::Size size, bool nearest) {
  const cv::Rect inner(crop_edge, crop_edge, image.cols - 2 * crop_edge, image.rows - 2 * crop_edge);
  const cv::Mat cropped = image(inner);
  if (cropped.size() == size) return cropped;
  // Area averaging is the right filter for shrinking colour; it degrades to nearest-like
  // blocks when enlarging, where linear is the better choice.
  const bool shrinking = size.width < cropped.cols;
  const int interpolation = nearest ? cv::INTER_NEAREST : shrinking ? cv::INTER_AREA : cv::INTER_LINEAR;
  cv::Mat resized;
  cv::resize(cropped, resized, size, 0, 0, interpolation);
  return resized;
}

ImageF to_rgb_float(const cv::Mat& bgr8) {
  ImageF out(bgr8.cols, bgr8.rows, 3);
  for (int y = 0; y < bgr8.rows; ++y) {
    const cv::Vec3b* in = bgr8.ptr<cv::Vec3b>(y);
    float* row = out.row(y);
    for (int x = 0; x < bgr8.cols; ++x) {
      row[3 * x + 0] = in[x][2] / 255.f;
      row[3 * x + 1] = in[x][1] / 255.f;
      row[3 * x + 2] = in[x][0] / 255.f;
    }
  }
  return out;
}

ImageF to_metres(const cv::Mat& depth16, double depth_scale) {
  ImageF out(depth16.cols, depth16.rows, 1);
  for (int y = 0; y < depth16.rows; ++y) {
    const uint16_t* in = depth16.ptr<uint16_t>(y);
    float* row = out.row(y);
    for (int x = 0; x < depth16.cols; ++x) {
      // Divided in double, so that metres are the correctly rounded v / scale.
      const float metres = static_cast<float>(in[x] / depth_scale);
      // 0 in the file means "no measurement"; keep 0, and guard against any non-finite value.
      row[x] = std::isfinite(metres) && metres > 0 ? metres : 0.f;
    }
  }
  return out;
}

ImageI32 to_labels(const cv::Mat& labels32) {
  ImageI32 out(labels32.cols, labels32.rows, 1);
  for (int y = 0; y < labels32.rows; ++y) {
    const int32_t* in = labels32.ptr<int32_t>(y);
    std::copy(in, in + labels32.cols, out.row(y));
  }
  return out;
}

}  // namespace

Intrinsics delivered_intrinsics(const Intrinsics& stored, const DatasetOptions& options) {
  const int c = options.crop_edge;
  Intrinsics k = stored.cropped(c, c, stored.width - 2 * c, stored.height - 2 * c);
  if (options.downscale != 1.0) k = k.scaled(options.downscale);
  return k;
}

Frame build_frame(const cv::Mat& color_bgr8, const cv::Mat& depth16, const cv::Mat& labels32,
                  double depth_scale, int crop_edge, const Intrinsics& delivered) {
  const cv::Size size(delivered.width, delivered.height);
  Frame frame;
  frame.color = to_rgb_float(crop_and_resize(color_bgr8, crop_edge, size, /*nearest=*/false));
  frame.depth = to_metres(crop_and_resize(depth16, crop_edge, size, /*nearest=*/true), depth_scale);
  if (!labels32.empty())
    frame.labels = to_labels(crop_and_resize(labels32, crop_edge, size, /*nearest=*/true));
  frame.intrinsics = delivered;
  return frame;
}

}  // namespace hierslam::io
