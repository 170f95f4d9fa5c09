// write_synth_sequence: renders every frame and writes the Replica (NICE-SLAM) layout plus the
// Semantic-NeRF label images, cam_params.json and info_semantic.json.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <hierslam/error.h>
#include <hierslam/synth.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/dataset_common.h"

namespace hierslam {
namespace {

namespace fs = std::filesystem;

constexpr double kDepthScale = 6553.5;  // Replica: metres = value / 6553.5
constexpr int kJpegQuality = 95;

std::string frame_name(const char* pattern, int i) {
  char buf[64];
  std::snprintf(buf, sizeof buf, pattern, i);
  return buf;
}

void write_image(const fs::path& path, const cv::Mat& image, const std::vector<int>& params = {}) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image, params);
  } catch (const cv::Exception& e) {
    throw Error(path.string() + ": cannot write image (" + e.what() + ")");
  }
  if (!ok) throw Error(path.string() + ": cannot write image");
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw Error(path.string() + ": cannot write file");
}

cv::Mat colour_to_bgr8(const ImageF& c) {
  cv::Mat m(c.height, c.width, CV_8UC3);
  for (int y = 0; y < c.height; ++y) {
    auto* row = m.ptr<uint8_t>(y);
    for (int x = 0; x < c.width; ++x)
      for (int ch = 0; ch < 3; ++ch) {  // OpenCV stores BGR
        const double v = std::clamp(static_cast<double>(c.at(x, y, 2 - ch)), 0.0, 1.0);
        row[3 * x + ch] = static_cast<uint8_t>(std::lround(v * 255));
      }
  }
  return m;
}

cv::Mat depth_to_u16(const ImageF& d) {
  cv::Mat m(d.height, d.width, CV_16UC1);
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x)
      m.at<uint16_t>(y, x) = static_cast<uint16_t>(
          std::clamp<long>(std::lround(d.at(x, y) * kDepthScale), 0, 65535));
  return m;
}

cv::Mat labels_to_u16(const ImageI32& l) {
  cv::Mat m(l.height, l.width, CV_16UC1);
  for (int y = 0; y < l.height; ++y)
    for (int x = 0; x < l.width; ++x) m.at<uint16_t>(y, x) = static_cast<uint16_t>(l.at(x, y));
  return m;
}

std::string pose_line(const Mat4& T) {
  std::string line;
  char buf[32];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, "%.17g", T(r, c));  // 17 digits: the double exactly
      line += (line.empty() ? "" : " ") + std::string(buf);
    }
  return line + "\n";
}

std::string cam_params_json(const Intrinsics& k) {
  nlohmann::ordered_json camera;  // Replica's key order
  camera["w"] = k.width;
  camera["h"] = k.height;
  camera["fx"] = k.fx;
  camera["fy"] = k.fy;
  camera["cx"] = k.cx;
  camera["cy"] = k.cy;
  camera["scale"] = kDepthScale;
  nlohmann::ordered_json j;
  j["camera"] = camera;
  return j.dump(4) + "\n";
}

std::string info_semantic_json(const std::vector<ClassInfo>& classes) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& c : classes)
    if (c.id != 0) list.push_back({{"id", c.id}, {"name", c.name}});
  nlohmann::ordered_json j;
  j["classes"] = list;
  return j.dump(2) + "\n";
}

// Removes the files of `dir` named prefix<number>suffix (as the dataset readers find frames) with
// number >= frames: what an earlier, longer sequence left in the folder (the Replica reader
// would take them as frames without poses).
void remove_frames_from(const fs::path& dir, const std::string& prefix, const std::string& suffix, int frames) {
  for (const io::NumberedFile& file : io::numbered_files(dir, prefix, suffix)) {
    if (file.number < frames) continue;
    std::error_code ec;
    if (!fs::remove(file.path, ec) || ec)
      throw Error(file.path.string() + ": cannot remove this frame of an earlier, longer sequence (" +
                  ec.message() + ")");
  }
}

void report_progress(int done, int total, double seconds) {
  const double eta = done > 0 ? seconds / done * (total - done) : 0;
  char buf[128];
  std::snprintf(buf, sizeof buf, "hierslam_synth: frame %d/%d, %.1f s elapsed, ETA %.1f s\n", done,
                total, seconds, eta);
  std::cerr << buf << std::flush;
}

}  // namespace

void write_synth_sequence(const SynthOptions& options, const std::string& out_dir,
                          const std::string& seq, bool progress) {
  const SynthScene scene(options);
  for (const auto& c : scene.classes())
    if (c.id < 0 || c.id > 65535)
      throw Error("synthetic sequence: class id " + std::to_string(c.id) +
                  " does not fit the 16-bit label images");
  const fs::path root = fs::path(out_dir) / seq;
  const fs::path results = root / "results", semantic = root / "semantic_class";
  std::error_code ec;
  for (const auto& dir : {results, semantic}) {
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir.string() + ": cannot create folder (" + ec.message() + ")");
  }
  write_text(root / "cam_params.json", cam_params_json(scene.intrinsics()));
  write_text(root / "info_semantic.json", info_semantic_json(scene.classes()));

  const int frames = scene.options().frames;
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  std::string trajectory;
  for (int i = 0; i < frames; ++i) {
    const SynthView view = scene.render(i);
    write_image(results / frame_name("frame%06d.jpg", i), colour_to_bgr8(view.color),
                {cv::IMWRITE_JPEG_QUALITY, kJpegQuality});
    write_image(results / frame_name("depth%06d.png", i), depth_to_u16(view.depth));
    write_image(semantic / frame_name("semantic_class_%d.png", i), labels_to_u16(view.labels));
    trajectory += pose_line(view.camera_to_world);
    const auto now = std::chrono::steady_clock::now();
    if (progress && (i + 1 == frames || now - last_report > std::chrono::seconds(2))) {
      report_progress(i + 1, frames, std::chrono::duration<double>(now - start).count());
      last_report = now;
    }
  }
  write_text(root / "traj.txt", trajectory);
  remove_frames_from(results, "frame", ".jpg", frames);
  remove_frames_from(results, "depth", ".png", frames);
  remove_frames_from(semantic, "semantic_class_", ".png", frames);
}

}  // namespace hierslam
