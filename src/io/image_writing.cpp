// Writing renders and panels as PNG files (OpenCV does the encoding and the colour map).
#include <hierslam/error.h>
#include <hierslam/visualization.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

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

void save_id_panel_png(const std::string& path, const std::vector<ImageI32>& images) {
  if (images.empty()) throw Error(path + ": no images for the panel");
  int width = 0;
  for (const auto& im : images) {
    if (im.height != images[0].height) throw Error(path + ": panel images differ in height");
    width += im.width;
  }
  cv::Mat panel(images[0].height, width, CV_16UC1);
  int left = 0;
  for (const auto& im : images) {
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const int32_t id = im.at(x, y);
        panel.at<uint16_t>(y, left + x) = id >= 0 && id < 65535 ? uint16_t(id) : uint16_t(65535);
      }
    left += im.width;
  }
  write_png(path, panel);
}

}  // namespace hierslam

namespace hierslam {

void save_trajectory_plot(const std::string& path, const std::vector<Eigen::Vector3d>& estimate,
                          const std::vector<Eigen::Vector3d>& ground_truth, const std::string& title) {
  const std::vector<Eigen::Vector3d>& ref = ground_truth.empty() ? estimate : ground_truth;
  if (ref.empty()) throw Error(path + ": no positions to plot");
  // The plane of the two main directions of the reference positions (PCA), so a "top view"
  // needs no knowledge of which axis is up.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : ref) mean += p;
  mean /= double(ref.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : ref) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d a = eig.eigenvectors().col(2), b = eig.eigenvectors().col(1);
  if (cov.norm() < 1e-12) a = Eigen::Vector3d::UnitX(), b = Eigen::Vector3d::UnitY();
  const auto plane = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2d((p - mean).dot(a), (p - mean).dot(b));
  };
  Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
  for (const auto* traj : {&estimate, &ground_truth})
    for (const auto& p : *traj) {
      lo = lo.cwiseMin(plane(p));
      hi = hi.cwiseMax(plane(p));
    }
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-3});
  const int size = 800, margin = 60;
  const double scale = (size - 2 * margin) / span;
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  const auto pixel = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d q = (plane(p) - centre) * scale;
    return cv::Point(int(std::lround(size / 2 + q.x())), int(std::lround(size / 2 - q.y())));
  };
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  // Grid at a round metre step.
  double step = std::pow(10.0, std::floor(std::log10(span / 2)));
  if (span / step > 8) step *= 2;
  const double x0 = std::floor((centre.x() - span) / step) * step;
  for (double x = x0; x < centre.x() + span; x += step) {
    const int px = int(std::lround(size / 2 + (x - centre.x()) * scale));
    cv::line(img, {px, 0}, {px, size}, cv::Scalar(235, 235, 235), 1);
  }
  const double y0 = std::floor((centre.y() - span) / step) * step;
  for (double y = y0; y < centre.y() + span; y += step) {
    const int py = int(std::lround(size / 2 - (y - centre.y()) * scale));
    cv::line(img, {0, py}, {size, py}, cv::Scalar(235, 235, 235), 1);
  }
  const auto polyline = [&](const std::vector<Eigen::Vector3d>& traj, const cv::Scalar& colour) {
    for (size_t i = 1; i < traj.size(); ++i)
      cv::line(img, pixel(traj[i - 1]), pixel(traj[i]), colour, 2, cv::LINE_AA);
    if (!traj.empty()) cv::circle(img, pixel(traj.front()), 6, colour, 2, cv::LINE_AA);
  };
  polyline(ground_truth, cv::Scalar(60, 160, 60));
  polyline(estimate, cv::Scalar(40, 40, 220));
  const auto text = [&](const std::string& s, cv::Point at, const cv::Scalar& c) {
    cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, 0.55, c, 1, cv::LINE_AA);
  };
  if (!title.empty()) text(title, {margin, 30}, cv::Scalar(0, 0, 0));
  text("estimate", {size - 190, 30}, cv::Scalar(40, 40, 220));
  if (!ground_truth.empty()) text("ground truth", {size - 190, 52}, cv::Scalar(60, 160, 60));
  char grid[64];
  std::snprintf(grid, sizeof grid, "grid %.3g m, o = first frame", step);
  text(grid, {margin, size - 20}, cv::Scalar(80, 80, 80));
  write_png(path, img);
}

}  // namespace hierslam
