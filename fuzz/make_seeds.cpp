// Writes the seed corpora of fuzz/corpus/ (one folder per harness), mostly with the project's
// own writers so that the seeds are what the readers meet in practice:
//   make_fuzz_seeds <corpus dir>
// scripts/fuzz.sh does not run this; the seeds are committed. Rerun it when a format changes.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <hierslam/dataset.h>
#include <hierslam/error.h>
#include <hierslam/map_io.h>
#include <hierslam/slam.h>

#include "checkpoint_setup.h"

namespace fs = std::filesystem;
using namespace hierslam;

namespace {

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw Error(path.string() + ": cannot write");
}

void write_bytes(const fs::path& path, const std::vector<uchar>& bytes) {
  write_text(path, std::string(bytes.begin(), bytes.end()));
}

GaussianMap small_map(int semantic_dims) {
  GaussianMap map(semantic_dims);
  map.resize(3);
  for (size_t i = 0; i < map.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      map.means()[3 * i + k] = 0.1f * float(i + k);
      map.colors()[3 * i + k] = 0.25f * float(k + 1);
    }
    map.opacity_logits()[i] = 0.5f;
    map.log_radii()[i] = -3.0f;
    for (int d = 0; d < semantic_dims; ++d) map.semantics()[i * semantic_dims + d] = 0.1f * float(d);
  }
  return map;
}

void checkpoint_seeds(const fs::path& dir) {
  // A system that has seen no frame, and one after frame 0 (map, one keyframe, one pose).
  fuzz::make_checkpoint_system()->save_checkpoint((dir / "empty.ckpt").string());
  const Intrinsics k = fuzz::checkpoint_intrinsics();
  Frame frame;
  frame.intrinsics = k;
  frame.color = ImageF(k.width, k.height, 3, 0.5f);
  frame.depth = ImageF(k.width, k.height, 1, 2.0f);
  frame.gt_camera_to_world = Mat4::Identity();
  const auto slam = fuzz::make_checkpoint_system();
  slam->process(frame);
  slam->save_checkpoint((dir / "frame0.ckpt").string());
}

void image_seeds(const fs::path& dir) {
  std::vector<uchar> bytes;
  cv::imencode(".png", cv::Mat(3, 4, CV_8UC3, cv::Scalar(10, 20, 30)), bytes);
  write_bytes(dir / "color.png", bytes);
  cv::imencode(".jpg", cv::Mat(3, 4, CV_8UC3, cv::Scalar(10, 20, 30)), bytes);
  write_bytes(dir / "color.jpg", bytes);
  cv::imencode(".png", cv::Mat(3, 4, CV_16UC1, cv::Scalar(5000)), bytes);
  write_bytes(dir / "depth.png", bytes);
  cv::imencode(".png", cv::Mat(3, 4, CV_8UC1, cv::Scalar(7)), bytes);
  write_bytes(dir / "labels.png", bytes);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_fuzz_seeds <corpus dir>\n";
    return 2;
  }
  const fs::path root = argv[1];
  auto folder = [&](const char* name) {
    fs::create_directories(root / name);
    return root / name;
  };
  try {
    const fs::path ply = folder("map_ply");
    save_map_ply((ply / "plain.ply").string(), small_map(0));
    save_map_ply((ply / "semantic.ply").string(), small_map(2));

    checkpoint_seeds(folder("checkpoint"));

    write_text(folder("class_tree") / "small.json",
               R"({"format": "hierslam-tree", "version": 1, "name": "small", "levels": [2, 2],
"nodes": [{"id": 0, "name": "a", "level": 0, "parent": null, "index": 0},
          {"id": 1, "name": "b", "level": 0, "parent": null, "index": 1},
          {"id": 2, "name": "a1", "level": 1, "parent": 0, "index": 0},
          {"id": 3, "name": "a2", "level": 1, "parent": 0, "index": 1},
          {"id": 4, "name": "b1", "level": 1, "parent": 1, "index": 0}],
"classes": [{"id": 0, "name": "void", "leaf": 4}, {"id": 1, "name": "x", "leaf": 2},
            {"id": 5, "name": "y", "leaf": 3}]}
)");

    const fs::path config = folder("slam_config");
    write_text(config / "full.json", slam_config_to_json(fuzz::checkpoint_config()));
    write_text(config / "partial.json",
               R"({"tracking": {"iterations": 10, "optimizer": "ceres"},
"mapping": {"prune_iterations": [0, 5], "window": 4}, "data": {"downscale": 0.5}}
)");

    std::vector<StampedPose> poses(3);
    for (size_t i = 0; i < poses.size(); ++i) {
      poses[i].timestamp = 1305031102.160407 + 0.03 * double(i);
      poses[i].camera_to_world = Mat4::Identity();
      poses[i].camera_to_world(0, 3) = 0.1 * double(i);
    }
    write_tum_trajectory((folder("tum_trajectory") / "three.txt").string(), poses);

    const fs::path pose = folder("pose_files");
    write_text(pose / "matrix_per_line.txt",
               "1 0 0 0.5 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0.6 0 1 0 0 0 0 1 0 0 0 0 1\n");
    write_text(pose / "matrix4.txt", "1 0 0 0.5\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    write_text(pose / "invalid_pose.txt", "-inf -inf -inf -inf\n-inf -inf -inf -inf\n"
                                          "-inf -inf -inf -inf\n-inf -inf -inf -inf\n");
    write_text(pose / "open3d.log", "0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
                                    "1 1 2\n1 0 0 0.1\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");

    const fs::path intrinsics = folder("intrinsics");
    write_text(intrinsics / "cam_params.json",
               R"({"camera": {"w": 640, "h": 480, "fx": 600.0, "fy": 600.0, "cx": 319.5, "cy": 239.5, "scale": 1000.0}})"
               "\n");
    write_text(intrinsics / "open3d.json",
               R"({"width": 640, "height": 480, "intrinsic_matrix": [525.0, 0, 0, 0, 525.0, 0, 319.5, 239.5, 1]})"
               "\n");
    write_text(intrinsics / "scannet.txt", "577.87 0 319.5 0\n0 577.87 239.5 0\n0 0 1 0\n0 0 0 1\n");

    image_seeds(folder("image_files"));
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
