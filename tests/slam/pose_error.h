#pragma once
// How far an estimated world-to-camera pose is from the truth, for the tracking tests.
#include <hierslam/se3.h>

namespace hierslam::testing {

/// Camera-centre distance (metres) and rotation angle (degrees) between two T_cw.
struct PoseError {
  double translation = 0, degrees = 0;
};

inline PoseError pose_error(const Mat4& estimate, const Mat4& truth) {
  const Mat4 a = se3_inverse(estimate), b = se3_inverse(truth);
  PoseError e;
  e.translation = (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
  e.degrees = so3_log(a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>()).norm() * 180 /
              3.14159265358979323846;
  return e;
}

}  // namespace hierslam::testing
