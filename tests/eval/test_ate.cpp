// ATE: exact recovery of a rigid transform, reflections, a noise case by hand, skipped frames,
// and the real TUM trajectories against the numbers of the `evo` tool.
#include <gtest/gtest.h>
#include <hierslam/dataset.h>
#include <hierslam/error.h>
#include <hierslam/evaluation.h>
#include <hierslam/se3.h>

#include <cmath>
#include <limits>
#include <random>

#include "test_support.h"

using namespace hierslam;

namespace {

Mat4 pose(const Eigen::Vector3d& centre, const Eigen::Vector3d& rotation_vector = {0, 0, 0}) {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = so3_exp(rotation_vector);
  T.topRightCorner<3, 1>() = centre;
  return T;
}

// A wandering camera path (not collinear, not planar) with random orientations.
std::vector<Mat4> random_trajectory(size_t n, unsigned seed, bool planar = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> step(0, 0.1);
  std::vector<Mat4> poses;
  Eigen::Vector3d c(0, 0, 0);
  for (size_t i = 0; i < n; ++i) {
    c += Eigen::Vector3d(step(rng), step(rng), planar ? 0.0 : step(rng));
    poses.push_back(pose(c, Eigen::Vector3d(step(rng), step(rng), step(rng))));
  }
  return poses;
}

std::vector<Mat4> transformed(const Mat4& T, const std::vector<Mat4>& poses) {
  std::vector<Mat4> out;
  for (const Mat4& P : poses) out.push_back(T * P);
  return out;
}

double rotation_determinant(const AteResult& r) {
  return r.alignment.topLeftCorner<3, 3>().determinant();
}

}  // namespace

TEST(Ate, RigidlyMovedTrajectoryHasZeroErrorAndRecoversTheTransform) {
  const std::vector<Mat4> gt = random_trajectory(50, 1);
  // The estimate lives in another world frame: est_i = T0 * gt_i.
  const Mat4 T0 = se3_exp((Vec6() << 1.5, -2.0, 0.7, 0.9, -2.1, 0.4).finished());
  const AteResult r = compute_ate(transformed(T0, gt), gt);
  EXPECT_EQ(r.frames, 50u);
  EXPECT_LT(r.rmse, 1e-12);
  EXPECT_LT(r.max, 1e-12);
  EXPECT_LT((r.alignment - se3_inverse(T0)).norm(), 1e-12);
}

TEST(Ate, PlanarTrajectoryGetsARotationNotAReflection) {
  // Coplanar centres: the cross-covariance is rank 2, where a plain U V^T may be a reflection.
  const std::vector<Mat4> gt = random_trajectory(30, 2, /*planar=*/true);
  const Mat4 T0 = se3_exp((Vec6() << 0.3, 0.2, -0.1, 0.4, 1.1, -0.6).finished());
  const AteResult r = compute_ate(transformed(T0, gt), gt);
  EXPECT_LT(r.rmse, 1e-12);
  EXPECT_NEAR(rotation_determinant(r), 1.0, 1e-12);
  EXPECT_LT((r.alignment - se3_inverse(T0)).norm(), 1e-12);
}

TEST(Ate, MirroredTrajectoryIsNotFittedByAReflection) {
  // est = gt mirrored in x: only a reflection would fit it exactly; a rotation must not.
  const std::vector<Mat4> gt = random_trajectory(40, 3);
  std::vector<Mat4> est = gt;
  for (Mat4& P : est) P(0, 3) = -P(0, 3);
  const AteResult r = compute_ate(est, gt);
  EXPECT_NEAR(rotation_determinant(r), 1.0, 1e-12);
  EXPECT_GT(r.rmse, 1e-3);
}

TEST(Ate, KnownErrors) {
  // Centres on the axes, the estimate scaled along each axis: +-x by 1.1, +-y by 0.8, +-z by
  // 1.05. The best rotation is the identity (the cross-covariance is diagonal and positive)
  // and the centroids coincide, so the errors are 0.1, 0.1, 0.2, 0.2, 0.05, 0.05.
  const double scale[3] = {1.1, 0.8, 1.05};
  std::vector<Mat4> gt, est;
  const Eigen::Vector3d offset(2, -1, 0.5);  // the ground truth is not centred
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {1.0, -1.0}) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      c[axis] = sign;
      gt.push_back(pose(c + offset));
      est.push_back(pose(scale[axis] * c));
    }
  // Put the estimate in another frame as well: nothing above changes.
  const Mat4 T0 = se3_exp((Vec6() << -0.4, 0.9, 0.1, -0.3, 0.2, 0.8).finished());
  const AteResult r = compute_ate(transformed(T0, est), gt);
  EXPECT_EQ(r.frames, 6u);
  EXPECT_NEAR(r.rmse, std::sqrt((0.01 + 0.04 + 0.0025) * 2 / 6), 1e-12);
  EXPECT_NEAR(r.mean, (0.1 + 0.2 + 0.05) * 2 / 6, 1e-12);
  EXPECT_NEAR(r.max, 0.2, 1e-12);
  EXPECT_NEAR(r.errors[2], 0.2, 1e-12);
  Mat4 expected = Mat4::Identity();
  expected.topRightCorner<3, 1>() = offset;
  EXPECT_LT((r.alignment - expected * se3_inverse(T0)).norm(), 1e-12);
}

TEST(Ate, SkipsFramesWithoutValidGroundTruth) {
  std::vector<Mat4> gt = random_trajectory(20, 4);
  std::vector<Mat4> est = gt;
  est[3](1, 3) += 5;  // far off, but its ground truth is flagged invalid
  est[7](2, 3) -= 5;  // far off, but its ground truth is inf (as ScanNet's bad poses)
  gt[7](0, 3) = std::numeric_limits<double>::infinity();
  std::vector<bool> valid(20, true);
  valid[3] = false;
  const AteResult r = compute_ate(est, gt, valid);
  EXPECT_EQ(r.frames, 18u);
  EXPECT_LT(r.max, 1e-12);
  EXPECT_TRUE(std::isnan(r.errors[3]));
  EXPECT_TRUE(std::isnan(r.errors[7]));
  EXPECT_FALSE(std::isnan(r.errors[4]));
}

TEST(Ate, RejectsBadInput) {
  const std::vector<Mat4> gt = random_trajectory(5, 5);
  EXPECT_THROW(compute_ate(random_trajectory(4, 6), gt), Error);
  EXPECT_THROW(compute_ate(gt, gt, std::vector<bool>(3, true)), Error);
  EXPECT_THROW(compute_ate(gt, gt, std::vector<bool>(5, false)), Error);
  std::vector<Mat4> bad = gt;
  bad[2](0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(compute_ate(bad, gt), Error);
}

TEST(AssociateTimestamps, NearestWithinTheGapTiesToTheEarlier) {
  const std::vector<double> reference = {0.0, 0.1, 0.2, 0.3};
  const std::vector<double> query = {0.05, 0.11, 0.26, 0.5, -0.01};
  const auto pairs = associate_timestamps(query, reference, 0.02);
  // 0.05 is 0.05 from both neighbours (over the gap); 0.11 -> 0.1; 0.26 too far; 0.5 beyond
  // the end; -0.01 -> 0.0.
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (std::pair<size_t, size_t>(1, 1)));
  EXPECT_EQ(pairs[1], (std::pair<size_t, size_t>(4, 0)));
  const auto tie = associate_timestamps({0.05}, reference, 0.06);
  ASSERT_EQ(tie.size(), 1u);
  EXPECT_EQ(tie[0].second, 0u);
}

namespace {

struct TumCase {
  const char* ground_truth;
  const char* estimate;
  size_t pairs;
  double rmse, mean, max;
};

// ATE of a TUM estimate against its ground truth: association by nearest timestamp within
// 0.02 s (each estimate stamp to the nearest ground-truth stamp), then compute_ate.
AteResult tum_ate(const std::string& dir, const TumCase& c, size_t* pairs_found) {
  const auto gt = read_tum_trajectory(dir + "/tum_trajectories/" + c.ground_truth);
  const auto est = read_tum_trajectory(dir + "/tum_trajectories/" + c.estimate);
  std::vector<double> gt_stamps, est_stamps;
  for (const auto& p : gt) gt_stamps.push_back(p.timestamp);
  for (const auto& p : est) est_stamps.push_back(p.timestamp);
  std::vector<Mat4> gt_poses, est_poses;
  for (auto [i, j] : associate_timestamps(est_stamps, gt_stamps, 0.02)) {
    est_poses.push_back(est[i].camera_to_world);
    gt_poses.push_back(gt[j].camera_to_world);
  }
  *pairs_found = est_poses.size();
  return compute_ate(est_poses, gt_poses);
}

}  // namespace

TEST(Ate, MatchesEvoOnRealTumTrajectories) {
  HIERSLAM_REQUIRE_SHARED_DATA(dir);
  // Reference numbers from evo 1.38.1 (pip install evo), the published TUM evaluation tool:
  //   evo_ape tum <ground truth> <estimate> -a --t_max_diff 0.02
  // (SE(3) Umeyama alignment, no scale; translation APE), read at full precision through its
  // Python API (evo.core.sync.associate_trajectories + PoseTrajectory3D.align + metrics.APE).
  // The brief's tolerance was 1e-3 m; the agreement is far closer, so the test asks 1e-6 m.
  const TumCase cases[] = {
      {"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", 786, 0.013473468,
       0.012029476, 0.034727202},
      {"fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt", 2225, 0.008145957, 0.007516934,
       0.024337840},
  };
  for (const TumCase& c : cases) {
    size_t pairs = 0;
    const AteResult r = tum_ate(dir, c, &pairs);
    EXPECT_EQ(pairs, c.pairs) << c.estimate;
    EXPECT_EQ(r.frames, c.pairs) << c.estimate;
    EXPECT_NEAR(r.rmse, c.rmse, 1e-6) << c.estimate;
    EXPECT_NEAR(r.mean, c.mean, 1e-6) << c.estimate;
    EXPECT_NEAR(r.max, c.max, 1e-6) << c.estimate;
  }
}
