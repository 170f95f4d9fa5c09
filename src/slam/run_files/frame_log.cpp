// frames.jsonl and camera.json (frame_log.h).
#include "slam/run_files/frame_log.h"

#include <hierslam/error.h>

#include <cmath>
#include <vector>

#include <nlohmann/json.hpp>

namespace hierslam {
namespace fs = std::filesystem;
namespace {

// JSON has no NaN or infinity: a loss that is not finite is written as null.
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The lines of `path` for frames before `first_frame`; lines that are not a frame's object
// (a line cut short by a crash) are dropped, since the frames they stood for are run again.
std::vector<std::string> kept_lines(const fs::path& path, size_t first_frame) {
  std::vector<std::string> kept;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("frame") || !j["frame"].is_number_integer()) continue;
    if (j["frame"].get<long long>() >= 0 && size_t(j["frame"].get<long long>()) < first_frame) kept.push_back(line);
  }
  return kept;
}

}  // namespace

FrameLog::FrameLog(const fs::path& path, size_t first_frame) : path_(path) {
  const std::vector<std::string> kept = first_frame > 0 ? kept_lines(path, first_frame) : std::vector<std::string>{};
  {
    std::ofstream rewrite(path, std::ios::trunc);
    if (!rewrite) throw Error(path.string() + ": cannot write");
    for (const auto& line : kept) rewrite << line << '\n';
    if (!rewrite) throw Error(path.string() + ": writing failed");
  }
  out_.open(path, std::ios::app);
  if (!out_) throw Error(path.string() + ": cannot write");
}

void FrameLog::append(const FrameReport& r, double timestamp, const Mat4& world_to_camera, double seconds,
                      size_t gaussians, size_t keyframes) {
  nlohmann::json pose = nlohmann::json::array();
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) pose.push_back(world_to_camera(row, col));
  const nlohmann::json j = {
      {"frame", r.index},
      {"timestamp", timestamp},
      {"world_to_camera", pose},
      {"tracked", r.tracked},
      {"tracking_failed", r.tracking.failed},
      {"tracking_failure", r.tracking.failure},
      {"tracking_initial_loss", number(r.tracking.initial_loss)},
      {"tracking_loss", number(r.tracking.final_loss)},
      {"tracking_iterations", r.tracking.iterations},
      {"tracking_renders", r.tracking.renders},
      {"tracking_seconds", r.tracking.seconds},
      {"loss_jump", r.loss_jump},
      {"keyframe", r.keyframe},
      {"mapped", r.mapped},
      {"mapping_iterations", r.mapping_iterations},
      {"mapping_seconds", r.mapping_seconds},
      {"mapping_loss", number(r.mapping_final_loss)},
      {"mapping_semantic_loss", number(r.mapping_semantic_loss)},
      {"gaussians_added", r.gaussians_added},
      {"gaussians_pruned", r.gaussians_pruned},
      {"gaussians", gaussians},
      {"keyframes", keyframes},
      {"seconds", seconds},
  };
  out_ << j.dump() << '\n';
  out_.flush();  // a viewer following the run reads whole lines as they come
  if (!out_) throw Error(path_.string() + ": writing failed");
}

void write_camera_json(const fs::path& path, const Intrinsics& k) {
  const nlohmann::json j = {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy},
                            {"width", k.width}, {"height", k.height}};
  std::ofstream out(path);
  if (!out) throw Error(path.string() + ": cannot write");
  out << j.dump(2) << '\n';
  if (!out) throw Error(path.string() + ": writing failed");
}

}  // namespace hierslam
