#pragma once
// Ground-truth pose files of the datasets (all camera-to-world 4x4 matrices).
//
// One rule for every reader: a NaN is an error naming the file and line (a broken file); an
// inf marks a pose the dataset could not recover (ScanNet's convention), so that pose is
// absent; a finite matrix that is not a rigid transform is an error.
#include <optional>
#include <string>
#include <vector>

#include <hierslam/se3.h>

namespace hierslam::io {

/// The pose rule above for a matrix read from `where` ("file:line" or "file:lines a-b").
std::optional<Mat4> checked_pose(const Mat4& camera_to_world, const std::string& where);

/// Replica traj.txt: one row-major 4x4 per line (16 numbers).
std::vector<std::optional<Mat4>> read_matrix_per_line_trajectory(const std::string& path);

/// ScanNet pose/%d.txt: a 4x4 matrix, one row of 4 numbers per line.
std::optional<Mat4> read_pose_matrix_file(const std::string& path);

/// A 4x4 matrix file (4 rows of 4 numbers) without the pose rule, e.g. ScanNet's intrinsics.
Mat4 read_matrix4_file(const std::string& path, const std::string& what);

/// Open3D .log trajectory: per pose a line of 3 integers (frame ids), then the 4 rows of the
/// 4x4 camera-to-world. Returned in file order.
std::vector<std::optional<Mat4>> read_open3d_log(const std::string& path);

}  // namespace hierslam::io
