// ScanNet as exported by its SensReader:
//   <scene>/color/%d.jpg (1296x968), depth/%d.png (uint16 mm, 640x480),
//   pose/%d.txt (4x4 camera-to-world; inf where the pose was lost),
//   intrinsic/intrinsic_depth.txt (4x4), label-filt/%d.png (optional, raw ScanNet ids),
//   scannetv2-labels.combined.tsv (optional class list) in <scene> or the data root.
// Colour and labels are resized to the depth resolution, where the depth intrinsics hold.
#include "io/dataset_common.h"
#include "io/image_files.h"
#include "io/intrinsics_files.h"

namespace hierslam::io {

namespace fs = std::filesystem;

namespace {
constexpr double kDepthScale = 1000;  // millimetres
}

SequenceIndex index_scannet(const std::string& data_root, const std::string& sequence) {
  const fs::path root(data_root);
  const fs::path scene = root / sequence;
  const std::string layout =
      "<root>/<scene>/color/%d.jpg, depth/%d.png, pose/%d.txt, intrinsic/intrinsic_depth.txt "
      "(and optionally label-filt/%d.png, scannetv2-labels.combined.tsv in <scene> or <root>)";
  if (!fs::is_directory(scene / "color") || !fs::is_directory(scene / "depth"))
    throw missing_sequence_error("scannet", scene, layout);

  const std::vector<NumberedFile> images = numbered_files(scene / "color", "", ".jpg");
  if (images.empty()) throw Error((scene / "color").string() + ": no %d.jpg images");

  SequenceIndex index;
  index.kind = "scannet";
  index.path = scene.string();
  index.depth_scale = kDepthScale;
  index.resize_to_depth = true;

  // intrinsic_depth.txt has no image size: take it from the first depth image.
  const std::string first_depth = (scene / "depth" / (std::to_string(images[0].number) + ".png")).string();
  const cv::Mat depth0 = read_depth_file(first_depth);
  const fs::path intrinsics_file = scene / "intrinsic" / "intrinsic_depth.txt";
  if (!fs::is_regular_file(intrinsics_file))
    throw Error(intrinsics_file.string() + ": missing camera intrinsics; expected " + layout);
  index.intrinsics = read_scannet_intrinsics(intrinsics_file.string(), depth0.cols, depth0.rows);

  if (const auto tsv = first_existing_file(
          {scene / "scannetv2-labels.combined.tsv", root / "scannetv2-labels.combined.tsv"}))
    index.classes = read_class_list(tsv->string());

  const bool has_poses = fs::is_directory(scene / "pose");
  const bool has_labels = fs::is_directory(scene / "label-filt");
  for (const NumberedFile& image : images) {
    const std::string n = std::to_string(image.number);
    FrameSource frame;
    frame.color_path = image.path.string();
    frame.depth_path = (scene / "depth" / (n + ".png")).string();
    if (has_poses) frame.pose_path = (scene / "pose" / (n + ".txt")).string();
    if (has_labels) frame.labels_path = (scene / "label-filt" / (n + ".png")).string();
    index.frames.push_back(std::move(frame));
  }
  return index;
}

}  // namespace hierslam::io
