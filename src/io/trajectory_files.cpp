// Trajectories in the TUM format: "timestamp tx ty tz qx qy qz qw" per line, camera-to-world.
#include <hierslam/dataset.h>
#include <hierslam/error.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "io/text_files.h"

namespace hierslam {

std::vector<StampedPose> read_tum_trajectory(const std::string& path) {
  std::vector<StampedPose> poses;
  for (const io::NumberLine& line : io::read_number_lines(path, "TUM trajectory")) {
    const std::string where = io::file_line(path, line.line_no);
    const std::vector<double>& v = line.values;
    if (v.size() != 8)
      throw Error(where + ": expected 8 numbers (timestamp tx ty tz qx qy qz qw), found " +
                  std::to_string(v.size()));
    for (double x : v)
      if (!std::isfinite(x)) throw Error(where + ": NaN or inf in a pose");
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // Eigen takes (w, x, y, z)
    // Files print quaternions to a few digits; renormalise, but a zero one is no rotation.
    if (q.norm() < 1e-6) throw Error(where + ": the quaternion is zero");
    q.normalize();
    StampedPose pose;
    pose.timestamp = v[0];
    pose.camera_to_world.topLeftCorner<3, 3>() = q.toRotationMatrix();
    pose.camera_to_world.topRightCorner<3, 1>() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(pose);
  }
  return poses;
}

namespace {

// The shortest text that reads back as the same double: TUM timestamps such as
// 1305031102.160407 need 16 significant digits, frame indices need none.
std::string exact_number(double x) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, result.ptr);
}

}  // namespace

void write_tum_trajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  std::ofstream out(path);
  if (!out) throw Error(path + ": cannot write trajectory");
  out << "# timestamp tx ty tz qx qy qz qw\n";
  for (size_t i = 0; i < poses.size(); ++i) {
    const Mat4& T = poses[i].camera_to_world;
    if (!T.allFinite() || !std::isfinite(poses[i].timestamp))
      throw Error(path + ": pose " + std::to_string(i) + " is not finite; not writing it");
    Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // q and -q are one rotation; print the w >= 0 one
    // 9 significant digits: better than a nanometre at a metre, and a rotation to ~1e-9.
    char values[256];
    std::snprintf(values, sizeof values, " %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", T(0, 3), T(1, 3),
                  T(2, 3), q.x(), q.y(), q.z(), q.w());
    out << exact_number(poses[i].timestamp) << values;
  }
  if (!out) throw Error(path + ": write failed");
}

}  // namespace hierslam
