// TUM RGB-D:
//   <seq>/rgb.txt, depth.txt (lines "timestamp path", '#' comments), groundtruth.txt (optional,
//   "timestamp tx ty tz qx qy qz qw"); depth PNGs are uint16 with metres = v / 5000.
// Each rgb frame is paired with the nearest depth image in time (at most 0.02 s apart; frames
// without one are dropped) and the nearest ground-truth pose (at most 0.02 s, else absent).
// Intrinsics: cam_params.json in <seq> or the data root, else the freiburg1/2/3 calibration
// told by the sequence name.
#include <algorithm>
#include <cmath>

#include "io/dataset_common.h"
#include "io/intrinsics_files.h"
#include "io/text_files.h"

namespace hierslam::io {

namespace fs = std::filesystem;

namespace {

constexpr double kDepthScale = 5000;
constexpr double kMaxTimeGap = 0.02;  // seconds, as TUM's associate.py

struct StampedFile {
  double timestamp = 0;
  std::string path;
};

// rgb.txt / depth.txt: "timestamp path" per line; paths are relative to the sequence folder.
std::vector<StampedFile> read_file_list(const fs::path& list, const fs::path& seq) {
  std::vector<StampedFile> files;
  for (const TextLine& line : read_text_lines(list.string(), "TUM file list")) {
    const std::string where = file_line(list.string(), line.line_no);
    if (line.words.size() != 2)
      throw Error(where + ": expected \"timestamp path\", found " + std::to_string(line.words.size()) +
                  " words");
    const double t = parse_number(line.words[0], where);
    if (!std::isfinite(t)) throw Error(where + ": timestamp is not finite");
    files.push_back({t, (seq / line.words[1]).string()});
  }
  std::stable_sort(files.begin(), files.end(),
                   [](const StampedFile& a, const StampedFile& b) { return a.timestamp < b.timestamp; });
  return files;
}

// Index of the element of `sorted` (by timestamp) nearest to t, if within kMaxTimeGap.
template <typename T>
std::optional<size_t> nearest_in_time(const std::vector<T>& sorted, double t) {
  const auto after = std::lower_bound(sorted.begin(), sorted.end(), t,
                                      [](const T& e, double value) { return e.timestamp < value; });
  std::optional<size_t> best;
  double best_gap = kMaxTimeGap;
  const auto consider = [&](typename std::vector<T>::const_iterator it) {
    const double gap = std::abs(it->timestamp - t);
    if (gap <= best_gap) {
      best_gap = gap;
      best = static_cast<size_t>(it - sorted.begin());
    }
  };
  if (after != sorted.begin()) consider(after - 1);
  if (after != sorted.end()) consider(after);
  return best;
}

// The TUM calibrations (https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats), all 640x480.
std::optional<Intrinsics> tum_intrinsics_from_name(const std::string& sequence) {
  const auto has = [&](const char* s) { return sequence.find(s) != std::string::npos; };
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  if (has("freiburg1") || has("fr1")) {
    k.fx = 517.3, k.fy = 516.5, k.cx = 318.6, k.cy = 255.3;
  } else if (has("freiburg2") || has("fr2")) {
    k.fx = 520.9, k.fy = 521.0, k.cx = 325.1, k.cy = 249.7;
  } else if (has("freiburg3") || has("fr3")) {
    k.fx = 535.4, k.fy = 539.2, k.cx = 320.1, k.cy = 247.6;
  } else {
    return std::nullopt;
  }
  return k;
}

}  // namespace

SequenceIndex index_tum(const std::string& data_root, const std::string& sequence) {
  const fs::path root(data_root);
  const fs::path seq = root / sequence;
  if (!fs::is_regular_file(seq / "rgb.txt") || !fs::is_regular_file(seq / "depth.txt"))
    throw missing_sequence_error(
        "tum", seq,
        "<root>/<seq>/rgb.txt, depth.txt (\"timestamp path\" per line) and optionally groundtruth.txt "
        "(\"timestamp tx ty tz qx qy qz qw\") and cam_params.json");

  SequenceIndex index;
  index.kind = "tum";
  index.path = seq.string();
  index.depth_scale = kDepthScale;
  if (const auto cam = first_existing_file({seq / "cam_params.json", root / "cam_params.json"})) {
    const CamParams params = read_cam_params_json(cam->string());
    index.intrinsics = params.intrinsics;
    index.depth_scale = params.depth_scale.value_or(kDepthScale);
  } else if (const auto k = tum_intrinsics_from_name(sequence)) {
    index.intrinsics = *k;
    index.notes.push_back(seq.string() + ": no cam_params.json; using the published calibration of the "
                          "freiburg camera its name gives (" + std::to_string(k->width) + "x" +
                          std::to_string(k->height) + ", fx " + std::to_string(k->fx).substr(0, 5) + ")");
  } else {
    throw Error("tum: cannot tell the camera of " + seq.string() +
                " from its name (no freiburg1/2/3 in it); put a cam_params.json in it or in " +
                root.string());
  }

  const std::vector<StampedFile> rgb = read_file_list(seq / "rgb.txt", seq);
  const std::vector<StampedFile> depth = read_file_list(seq / "depth.txt", seq);
  std::vector<StampedPose> gt;
  if (fs::is_regular_file(seq / "groundtruth.txt")) gt = read_tum_trajectory((seq / "groundtruth.txt").string());
  std::stable_sort(gt.begin(), gt.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.timestamp < b.timestamp; });

  for (const StampedFile& color : rgb) {
    const std::optional<size_t> d = nearest_in_time(depth, color.timestamp);
    if (!d) continue;  // no depth image close enough in time: not an RGB-D frame
    FrameSource frame;
    frame.color_path = color.path;
    frame.depth_path = depth[*d].path;
    frame.timestamp = color.timestamp;
    if (const std::optional<size_t> g = nearest_in_time(gt, color.timestamp))
      frame.gt_camera_to_world = gt[*g].camera_to_world;
    index.frames.push_back(std::move(frame));
  }
  if (index.frames.empty())
    throw Error(seq.string() + ": no rgb.txt frame has a depth.txt image within 0.02 s");
  return index;
}

}  // namespace hierslam::io
