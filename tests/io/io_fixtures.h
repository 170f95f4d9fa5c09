#pragma once
// Tiny generated dataset sequences for the io tests, written with OpenCV into scratch folders.
//
// Every image has a pattern that tells pixels apart, so that crop, resize and channel order
// can be checked: depth (x, y) = kDepthBase + 100 x + y (in file units), labels (x, y) =
// 1 + x / 4 (+ the frame number), colour one flat RGB per frame (JPEG keeps a flat colour).
#include <hierslam/error.h>
#include <hierslam/se3.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

namespace hierslam::testing {

namespace fs = std::filesystem;

constexpr int kDepthBase = 1000;

inline void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path);
  out << text;
}

inline std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Keeps the first half of a file: a truncated image.
inline void cut_in_half(const fs::path& path) {
  const std::string bytes = read_bytes(path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
}

/// The flat RGB colour of frame i (bytes), far from grey so that a channel swap shows.
inline cv::Vec3b frame_rgb(int i) { return cv::Vec3b(200, static_cast<uchar>(40 + 10 * i), 10); }

inline void write_color(const fs::path& path, int w, int h, cv::Vec3b rgb) {
  fs::create_directories(path.parent_path());
  const cv::Mat bgr(h, w, CV_8UC3, cv::Scalar(rgb[2], rgb[1], rgb[0]));
  cv::imwrite(path.string(), bgr, {cv::IMWRITE_JPEG_QUALITY, 100});
}

/// uint16 depth with the pattern kDepthBase + 100 x + y (+ offset).
inline void write_depth(const fs::path& path, int w, int h, int offset = 0) {
  fs::create_directories(path.parent_path());
  cv::Mat depth(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) depth.at<uint16_t>(y, x) = static_cast<uint16_t>(kDepthBase + 100 * x + y + offset);
  cv::imwrite(path.string(), depth);
}

inline void write_flat_depth(const fs::path& path, int w, int h, uint16_t value) {
  fs::create_directories(path.parent_path());
  cv::imwrite(path.string(), cv::Mat(h, w, CV_16UC1, cv::Scalar(value)));
}

/// Labels 1 + x / 4 + extra, 8-bit or 16-bit.
inline void write_labels(const fs::path& path, int w, int h, int extra, int type) {
  fs::create_directories(path.parent_path());
  cv::Mat labels(h, w, type);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int id = 1 + x / 4 + extra;
      if (type == CV_8UC1)
        labels.at<uint8_t>(y, x) = static_cast<uint8_t>(id);
      else
        labels.at<uint16_t>(y, x) = static_cast<uint16_t>(id);
    }
  cv::imwrite(path.string(), labels);
}

/// A distinct rigid camera-to-world pose per frame.
inline Mat4 test_pose(int i) {
  Vec6 xi;
  xi << 0.1 * i, -0.2, 0.05 * i + 1, 0.02 * i, 0.3, -0.1 * i;
  return se3_exp(xi);
}

/// The 16 numbers of a 4x4 matrix, row-major, on one line (Replica's traj.txt).
inline std::string row_major_line(const Mat4& m) {
  std::string s;
  char v[40];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      std::snprintf(v, sizeof v, "%.17g", m(r, c));
      s += (s.empty() ? "" : " ") + std::string(v);
    }
  return s + "\n";
}

/// A 4x4 matrix, one row a line (ScanNet's pose and intrinsic files, Open3D's .log bodies).
inline std::string matrix_rows(const Mat4& m) {
  std::string s;
  char v[40];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(v, sizeof v, "%.17g", m(r, c));
      s += std::string(v) + (c < 3 ? " " : "\n");
    }
  }
  return s;
}

// ---- Replica ---------------------------------------------------------------------------------

constexpr int kReplicaW = 16, kReplicaH = 12;

/// The cam_params.json of the Replica fixture: 16x12, fx 20, fy 21, cx 7.5, cy 5.5, scale 1000.
inline const char* replica_cam_params() {
  return R"({"camera": {"w": 16, "h": 12, "fx": 20.0, "fy": 21.0, "cx": 7.5, "cy": 5.5, "scale": 1000.0}})";
}

/// <root>/<seq> in the NICE-SLAM layout with `frames` frames, 2 more poses than frames in
/// traj.txt, cam_params.json and (with labels) semantic_class/ and info_semantic.json.
inline void make_replica(const fs::path& root, const std::string& seq, int frames, bool labels = true,
                         bool cam_params = true) {
  const fs::path dir = root / seq;
  char name[64];
  for (int i = 0; i < frames; ++i) {
    std::snprintf(name, sizeof name, "frame%06d.jpg", i);
    write_color(dir / "results" / name, kReplicaW, kReplicaH, frame_rgb(i));
    std::snprintf(name, sizeof name, "depth%06d.png", i);
    write_depth(dir / "results" / name, kReplicaW, kReplicaH, i);
    if (labels) write_labels(dir / "semantic_class" / ("semantic_class_" + std::to_string(i) + ".png"),
                             kReplicaW, kReplicaH, i, CV_8UC1);
  }
  std::string traj;
  for (int i = 0; i < frames + 2; ++i) traj += row_major_line(test_pose(i));
  write_text(dir / "traj.txt", traj);
  if (cam_params) write_text(dir / "cam_params.json", replica_cam_params());
  if (labels)
    write_text(dir / "info_semantic.json",
               R"({"classes": [{"id": 1, "name": "wall"}, {"id": 2, "name": "floor"},
                               {"id": 3, "name": "chair"}, {"id": 4, "name": "table"},
                               {"id": 5, "name": "lamp"}, {"id": 6, "name": "sofa"},
                               {"id": 7, "name": "rug"}]})");
}

}  // namespace hierslam::testing
