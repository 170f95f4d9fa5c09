#pragma once
// Ground-truth pose files of the datasets (all camera-to-world 4x4 matrices).
//
// One rule for every reader: a NaN is an error naming the file and line (a broken file); an
// inf marks a pose the dataset could not recover (ScanNet's convention), so that pose is
// absent. A finite matrix within kPoseRigidTolerance of a rigid transform (rigid_error in
// se3.h) is projected onto the nearest one (nearest_rigid): datasets print poses with a few
// digits (7 significant digits leave |R^T R - I| near 1e-4, 3 decimals near 1.5e-3), and the
// engine needs exact rotations. Beyond the tolerance it is an error that shows the error and
// the tolerance.
#include <optional>
#include <string>
#include <vector>

#include <hierslam/se3.h>

namespace hierslam::io {

/// Poses further from rigid than this are refused (see above).
constexpr double kPoseRigidTolerance = 5e-3;
/// Poses further from rigid than this were projected and are counted in PoseRepairs; below
/// it a pose is only rounded in its last digits (ICL's 8-digit .log files reach 1e-7).
constexpr double kPoseRepairNoticeable = 1e-6;

/// What the pose rule did to a file's poses, for the log.
struct PoseRepairs {
  size_t projected = 0;   ///< poses with rigid_error above kPoseRepairNoticeable
  double max_error = 0;   ///< the largest rigid_error among all poses read
  /// "N of M poses were not quite rigid (largest |R^T R - I| 1.3e-4, tolerance 5e-3) and were
  /// projected onto the nearest rigid transform", or empty when none was.
  std::string note(const std::string& path, size_t total) const;
};

/// The pose rule above for a matrix read from `where` ("file:line" or "file:lines a-b").
/// Counts a projection in `repairs` when given.
std::optional<Mat4> checked_pose(const Mat4& camera_to_world, const std::string& where,
                                 PoseRepairs* repairs = nullptr);

/// Replica traj.txt: one row-major 4x4 per line (16 numbers).
std::vector<std::optional<Mat4>> read_matrix_per_line_trajectory(const std::string& path,
                                                                 PoseRepairs* repairs = nullptr);

/// ScanNet pose/%d.txt: a 4x4 matrix, one row of 4 numbers per line.
std::optional<Mat4> read_pose_matrix_file(const std::string& path, PoseRepairs* repairs = nullptr);

/// A 4x4 matrix file (4 rows of 4 numbers) without the pose rule, e.g. ScanNet's intrinsics.
Mat4 read_matrix4_file(const std::string& path, const std::string& what);

/// Open3D .log trajectory: per pose a line of 3 integers (frame ids), then the 4 rows of the
/// 4x4 camera-to-world. Returned in file order.
std::vector<std::optional<Mat4>> read_open3d_log(const std::string& path,
                                                 PoseRepairs* repairs = nullptr);

}  // namespace hierslam::io
