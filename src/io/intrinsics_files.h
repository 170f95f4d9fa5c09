#pragma once
// Camera intrinsics files of the datasets.
#include <optional>
#include <string>

#include <hierslam/camera.h>

namespace hierslam::io {

/// cam_params.json (NICE-SLAM / SplaTAM style): {"camera": {"w", "h", "fx", "fy", "cx", "cy",
/// "scale"}} where the optional "scale" is the depth scale (file value / scale = metres).
struct CamParams {
  Intrinsics intrinsics;
  std::optional<double> depth_scale;
};
CamParams read_cam_params_json(const std::string& path);

/// Open3D PinholeCameraIntrinsic json: "width", "height" and a column-major 3x3
/// "intrinsic_matrix".
Intrinsics read_open3d_intrinsics_json(const std::string& path);

/// ScanNet intrinsic/intrinsic_*.txt: a 4x4 matrix whose top-left 3x3 is K. The file has no
/// image size, so it is passed in.
Intrinsics read_scannet_intrinsics(const std::string& path, int width, int height);

}  // namespace hierslam::io
