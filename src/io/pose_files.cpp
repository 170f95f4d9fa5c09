#include "io/pose_files.h"

#include <hierslam/error.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "io/text_files.h"

namespace hierslam::io {
namespace {

std::string short_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2g", v);
  return text;
}

void reject_nan(const NumberLine& line, const std::string& path) {
  for (double v : line.values)
    if (std::isnan(v)) throw Error(file_line(path, line.line_no) + ": NaN in a pose");
}

void require_count(const NumberLine& line, size_t count, const std::string& path,
                   const std::string& what) {
  if (line.values.size() != count)
    throw Error(file_line(path, line.line_no) + ": expected " + std::to_string(count) + " numbers (" +
                what + "), found " + std::to_string(line.values.size()));
}

std::string lines_span(const std::string& path, int first, int last) {
  return path + ":lines " + std::to_string(first) + "-" + std::to_string(last);
}

// Four consecutive lines of four numbers, starting at lines[first], as the rows of a matrix.
Mat4 matrix_from_rows(const std::vector<NumberLine>& lines, size_t first, const std::string& path) {
  Mat4 m;
  for (int r = 0; r < 4; ++r) {
    const NumberLine& line = lines[first + r];
    require_count(line, 4, path, "a row of a 4x4 matrix");
    for (int c = 0; c < 4; ++c) m(r, c) = line.values[c];
  }
  return m;
}

}  // namespace

std::string PoseRepairs::note(const std::string& path, size_t total) const {
  if (projected == 0) return "";
  return path + ": " + std::to_string(projected) + " of " + std::to_string(total) +
         " poses were not quite rigid (largest error " + short_number(max_error) + ", tolerance " +
         short_number(kPoseRigidTolerance) + ") and were projected onto the nearest rigid transform";
}

std::optional<Mat4> checked_pose(const Mat4& camera_to_world, const std::string& where,
                                 PoseRepairs* repairs) {
  if (camera_to_world.array().isNaN().any()) throw Error(where + ": NaN in a pose");
  if (camera_to_world.array().isInf().any()) return std::nullopt;
  const double error = rigid_error(camera_to_world);
  if (!(error <= kPoseRigidTolerance))
    throw Error(where + ": not a rigid transform: its error (the largest of |R^T R - I| and the last "
                "row's distance from 0 0 0 1) is " + short_number(error) + ", beyond the tolerance " +
                short_number(kPoseRigidTolerance) + " for poses rounded in a file");
  if (repairs) {
    repairs->max_error = std::max(repairs->max_error, error);
    if (error > kPoseRepairNoticeable) ++repairs->projected;
  }
  return nearest_rigid(camera_to_world);
}

std::vector<std::optional<Mat4>> read_matrix_per_line_trajectory(const std::string& path,
                                                                 PoseRepairs* repairs) {
  std::vector<std::optional<Mat4>> poses;
  for (const NumberLine& line : read_number_lines(path, "trajectory")) {
    require_count(line, 16, path, "a row-major 4x4 camera-to-world");
    reject_nan(line, path);
    const Mat4 m = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(line.values.data());
    poses.push_back(checked_pose(m, file_line(path, line.line_no), repairs));
  }
  return poses;
}

Mat4 read_matrix4_file(const std::string& path, const std::string& what) {
  const std::vector<NumberLine> lines = read_number_lines(path, what);
  if (lines.size() != 4)
    throw Error(path + ": expected 4 rows of 4 numbers (" + what + "), found " +
                std::to_string(lines.size()) + " rows");
  return matrix_from_rows(lines, 0, path);
}

std::optional<Mat4> read_pose_matrix_file(const std::string& path, PoseRepairs* repairs) {
  const std::vector<NumberLine> lines = read_number_lines(path, "pose");
  if (lines.size() != 4)
    throw Error(path + ": expected 4 rows of 4 numbers (a 4x4 camera-to-world), found " +
                std::to_string(lines.size()) + " rows");
  for (const NumberLine& line : lines) reject_nan(line, path);
  return checked_pose(matrix_from_rows(lines, 0, path),
                      lines_span(path, lines.front().line_no, lines.back().line_no), repairs);
}

std::vector<std::optional<Mat4>> read_open3d_log(const std::string& path, PoseRepairs* repairs) {
  const std::vector<NumberLine> lines = read_number_lines(path, "Open3D trajectory log");
  if (lines.size() % 5 != 0)
    throw Error(path + ": an Open3D .log holds 5 lines per pose (3 ids, then 4 rows), found " +
                std::to_string(lines.size()) + " lines");
  std::vector<std::optional<Mat4>> poses;
  for (size_t first = 0; first < lines.size(); first += 5) {
    require_count(lines[first], 3, path, "the 3 frame ids that open each pose");
    for (size_t r = 1; r <= 4; ++r) reject_nan(lines[first + r], path);
    const Mat4 m = matrix_from_rows(lines, first + 1, path);
    poses.push_back(
        checked_pose(m, lines_span(path, lines[first + 1].line_no, lines[first + 4].line_no), repairs));
  }
  return poses;
}

}  // namespace hierslam::io
