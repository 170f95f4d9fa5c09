// Replica in the NICE-SLAM layout, with Semantic-NeRF style label images:
//   <seq>/results/frame%06d.jpg, depth%06d.png (uint16, metres = v / scale)
//   <seq>/traj.txt (one row-major 4x4 camera-to-world per line; may hold more poses than images)
//   <seq>/semantic_class/semantic_class_%d.png (optional; class id per pixel, same index)
//   info_semantic.json (optional class list) and cam_params.json, in <seq> or the data root.
#include <cstdio>

#include "io/dataset_common.h"
#include "io/intrinsics_files.h"
#include "io/pose_files.h"

namespace hierslam::io {

namespace fs = std::filesystem;

namespace {

// NICE-SLAM's Replica renders; used when no cam_params.json is found.
Intrinsics default_replica_intrinsics() {
  Intrinsics k;
  k.width = 1200;
  k.height = 680;
  k.fx = k.fy = 600;
  k.cx = 599.5;
  k.cy = 339.5;
  return k;
}
constexpr double kDefaultDepthScale = 6553.5;

std::string padded(const char* format, long number) {
  char name[64];
  std::snprintf(name, sizeof name, format, number);
  return name;
}

}  // namespace

SequenceIndex index_replica(const std::string& data_root, const std::string& sequence) {
  const fs::path root(data_root);
  const fs::path seq = root / sequence;
  const fs::path results = seq / "results";
  const fs::path traj = seq / "traj.txt";
  if (!fs::is_directory(results) || !fs::is_regular_file(traj))
    throw missing_sequence_error(
        "replica", seq,
        "<root>/<seq>/results/frame%06d.jpg, depth%06d.png, <root>/<seq>/traj.txt (and optionally "
        "cam_params.json in <seq> or <root>, <seq>/semantic_class/semantic_class_%d.png)");

  SequenceIndex index;
  index.kind = "replica";
  index.path = seq.string();
  index.intrinsics = default_replica_intrinsics();
  index.depth_scale = kDefaultDepthScale;
  if (const auto cam = first_existing_file({seq / "cam_params.json", root / "cam_params.json"})) {
    const CamParams params = read_cam_params_json(cam->string());
    index.intrinsics = params.intrinsics;
    index.depth_scale = params.depth_scale.value_or(kDefaultDepthScale);
  } else {
    index.notes.push_back(seq.string() + ": no cam_params.json in it or in " + root.string() +
                          "; using NICE-SLAM's Replica camera (1200x680, fx = fy = 600, depth scale 6553.5)");
  }
  if (const auto list = first_existing_file({seq / "info_semantic.json", root / "info_semantic.json"}))
    index.classes = read_class_list(list->string());

  const std::vector<NumberedFile> images = numbered_files(results, "frame", ".jpg");
  if (images.empty()) throw Error(results.string() + ": no frame%06d.jpg images");
  require_consecutive(images, results, [](long n) { return padded("frame%06ld.jpg", n); });
  PoseRepairs repairs;
  const std::vector<std::optional<Mat4>> poses = read_matrix_per_line_trajectory(traj.string(), &repairs);
  if (const std::string note = repairs.note(traj.string(), poses.size()); !note.empty())
    index.notes.push_back(note);
  // traj.txt may hold the poses of a longer sequence than the images present, never fewer.
  if (images.back().number >= static_cast<long>(poses.size()))
    throw Error(traj.string() + ": holds " + std::to_string(poses.size()) + " poses, but " +
                images.back().path.string() + " needs pose " + std::to_string(images.back().number));

  const fs::path labels_dir = seq / "semantic_class";
  const bool has_labels = fs::is_directory(labels_dir);
  for (const NumberedFile& image : images) {
    FrameSource frame;
    frame.color_path = image.path.string();
    frame.depth_path = (results / padded("depth%06ld.png", image.number)).string();
    if (has_labels) frame.labels_path = (labels_dir / padded("semantic_class_%ld.png", image.number)).string();
    frame.gt_camera_to_world = poses[image.number];
    index.frames.push_back(std::move(frame));
  }
  return index;
}

}  // namespace hierslam::io
