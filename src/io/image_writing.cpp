// Writing renders and panels as PNG files (OpenCV does the encoding and the colour map).
#include <hierslam/error.h>
#include <hierslam/visualization.h>

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hierslam {
namespace {

cv::Mat to_bgr8(const ImageF& rgb) {
  if (rgb.channels != 3) throw Error("save_color_png: expected 3 channels, got " + std::to_string(rgb.channels));
  cv::Mat out(rgb.height, rgb.width, CV_8UC3);
  for (int y = 0; y < rgb.height; ++y)
    for (int x = 0; x < rgb.width; ++x) {
      cv::Vec3b& px = out.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        const float v = std::isfinite(rgb.at(x, y, c)) ? rgb.at(x, y, c) : 0.f;
        px[2 - c] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
      }
    }
  return out;
}

void write_png(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot write PNG (" + e.what() + ")");
  }
  if (!ok) throw Error(path + ": cannot write PNG (does the folder exist and is it writable?)");
}

}  // namespace

void save_color_png(const std::string& path, const ImageF& rgb) { write_png(path, to_bgr8(rgb)); }

ImageF colorize_depth(const ImageF& depth, float max_depth) {
  if (depth.channels != 1) throw Error("colorize_depth: expected 1 channel");
  cv::Mat gray(depth.height, depth.width, CV_8UC1);
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.at(x, y);
      gray.at<uint8_t>(y, x) =
          static_cast<uint8_t>(std::lround(std::clamp(d / max_depth, 0.f, 1.f) * 255.f));
    }
  cv::Mat color;
  cv::applyColorMap(gray, color, cv::COLORMAP_TURBO);
  ImageF out(depth.width, depth.height, 3);
  for (int y = 0; y < depth.height; ++y)
    for (int x = 0; x < depth.width; ++x) {
      const bool valid = depth.at(x, y) > 0.f && std::isfinite(depth.at(x, y));
      const cv::Vec3b px = color.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = valid ? px[2 - c] / 255.f : 0.f;
    }
  return out;
}

void save_depth_png(const std::string& path, const ImageF& depth, float max_depth) {
  save_color_png(path, colorize_depth(depth, max_depth));
}

void save_panel_png(const std::string& path, const std::vector<ImageF>& images,
                    const std::vector<std::string>& labels) {
  if (images.empty()) throw Error(path + ": no images for the panel");
  std::vector<cv::Mat> parts;
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].height != images[0].height)
      throw Error(path + ": panel images differ in height");
    cv::Mat part = to_bgr8(images[i]);
    if (i < labels.size() && !labels[i].empty()) {
      const double scale = std::max(0.4, images[i].height / 600.0);
      const cv::Point at(6, int(18 * scale) + 4);
      cv::putText(part, labels[i], at, cv::FONT_HERSHEY_SIMPLEX, 0.6 * scale, cv::Scalar(0, 0, 0),
                  int(3 * scale) + 1, cv::LINE_AA);
      cv::putText(part, labels[i], at, cv::FONT_HERSHEY_SIMPLEX, 0.6 * scale,
                  cv::Scalar(255, 255, 255), int(scale) + 1, cv::LINE_AA);
    }
    parts.push_back(part);
  }
  cv::Mat panel;
  cv::hconcat(parts, panel);
  write_png(path, panel);
}

}  // namespace hierslam
