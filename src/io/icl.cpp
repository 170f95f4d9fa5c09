// ICL-NUIM in the Open3D layout:
//   <seq>/image/%05d.jpg (or color/%05d.jpg, as Open3D's own test data; or .png), depth/%05d.png
//   (uint16 mm), camera_primesense.json (Open3D pinhole intrinsics; optional), and a trajectory
//   in the Open3D .log format (optional): trajectory.log, else the one other .log file.
// A cam_params.json in <seq> or the data root, as the other readers take, overrides the
// intrinsics and, with its "scale", the depth scale: scripts/get_dataset.sh writes one for the
// TUM-format ICL-NUIM archives, whose depth is / 5000 rather than millimetres.
// Poses are matched to frames in order, as Open3D does.
#include "io/dataset_common.h"
#include "io/intrinsics_files.h"
#include "io/pose_files.h"

namespace hierslam::io {

namespace fs = std::filesystem;

namespace {

constexpr double kDepthScale = 1000;  // millimetres

Intrinsics default_icl_intrinsics() {
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 525;
  k.cx = 319.5;
  k.cy = 239.5;
  return k;
}

// trajectory.log, else the only .log in the folder; none is fine (no ground truth), several
// others are ambiguous.
std::optional<fs::path> find_trajectory_log(const fs::path& seq) {
  if (fs::is_regular_file(seq / "trajectory.log")) return seq / "trajectory.log";
  std::vector<fs::path> logs;
  for (const fs::directory_entry& e : fs::directory_iterator(seq))
    if (e.is_regular_file() && e.path().extension() == ".log") logs.push_back(e.path());
  if (logs.empty()) return std::nullopt;
  if (logs.size() > 1) {
    std::string names;
    for (const fs::path& p : logs) names += " " + p.filename().string();
    throw Error(seq.string() + ": several trajectory logs (" + names.substr(1) +
                "); name the ground truth trajectory.log");
  }
  return logs[0];
}

}  // namespace

SequenceIndex index_icl(const std::string& data_root, const std::string& sequence) {
  const fs::path root(data_root);
  const fs::path seq = root / sequence;
  const fs::path image_dir = fs::is_directory(seq / "image") ? seq / "image" : seq / "color";
  if (!fs::is_directory(image_dir) || !fs::is_directory(seq / "depth"))
    throw missing_sequence_error(
        "icl", seq,
        "<root>/<seq>/image/%05d.jpg, depth/%05d.png (and optionally camera_primesense.json and a "
        "trajectory .log in the Open3D format)");

  SequenceIndex index;
  index.kind = "icl";
  index.path = seq.string();
  index.depth_scale = kDepthScale;
  index.intrinsics = default_icl_intrinsics();
  if (const auto cam = first_existing_file({seq / "cam_params.json", root / "cam_params.json"})) {
    const CamParams params = read_cam_params_json(cam->string());
    index.intrinsics = params.intrinsics;
    index.depth_scale = params.depth_scale.value_or(kDepthScale);
  } else if (fs::is_regular_file(seq / "camera_primesense.json")) {
    index.intrinsics = read_open3d_intrinsics_json((seq / "camera_primesense.json").string());
  } else {
    index.notes.push_back(seq.string() + ": no cam_params.json or camera_primesense.json; using ICL-NUIM's "
                          "camera (640x480, fx = fy = 525 as the Open3D layout)");
  }

  std::vector<NumberedFile> images = numbered_files(image_dir, "", ".jpg");
  if (images.empty()) images = numbered_files(image_dir, "", ".png");
  if (images.empty()) throw Error(image_dir.string() + ": no %05d.jpg (or .png) images");
  // Poses are matched to images by position, so a gap would shift every later pose.
  const std::string first_name = images.front().path.filename().string();
  const std::string extension = images.front().path.extension().string();
  const int digits = int(first_name.size() - extension.size());
  require_consecutive(images, image_dir, [&](long n) {
    std::string name = std::to_string(n);
    if (int(name.size()) < digits) name.insert(0, size_t(digits) - name.size(), '0');
    return name + extension;
  });

  std::vector<std::optional<Mat4>> poses;
  if (const auto log = find_trajectory_log(seq)) {
    PoseRepairs repairs;
    poses = read_open3d_log(log->string(), &repairs);
    if (const std::string note = repairs.note(log->string(), poses.size()); !note.empty())
      index.notes.push_back(note);
  }

  for (size_t i = 0; i < images.size(); ++i) {
    FrameSource frame;
    frame.color_path = images[i].path.string();
    // The depth image carries the colour image's name (its number, zero-padded alike).
    frame.depth_path = (seq / "depth" / images[i].path.filename().replace_extension(".png")).string();
    if (i < poses.size()) frame.gt_camera_to_world = poses[i];
    index.frames.push_back(std::move(frame));
  }
  return index;
}

}  // namespace hierslam::io
