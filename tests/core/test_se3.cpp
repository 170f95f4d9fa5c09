#include <gtest/gtest.h>
#include <hierslam/camera.h>
#include <hierslam/se3.h>

#include <random>

using namespace hierslam;

TEST(Se3, ExpLogRoundTrip) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int k = 0; k < 200; ++k) {
    Vec6 xi;
    for (int i = 0; i < 6; ++i) xi[i] = u(rng);
    if (k % 4 == 0) xi.tail<3>() *= 1e-9;  // near-identity rotation branch
    const Mat4 T = se3_exp(xi);
    EXPECT_TRUE(is_valid_rigid(T));
    EXPECT_LT((se3_log(T) - xi).norm(), 1e-9) << xi.transpose();
  }
}

TEST(Se3, TranslationFirstAndLeftUpdate) {
  Vec6 xi = Vec6::Zero();
  xi << 0.1, -0.2, 0.3, 0, 0, 0;
  const Mat4 T = se3_exp(xi);
  EXPECT_NEAR(T(0, 3), 0.1, 1e-15);
  EXPECT_NEAR(T(1, 3), -0.2, 1e-15);
  EXPECT_NEAR(T(2, 3), 0.3, 1e-15);
  Mat4 A = se3_exp((Vec6() << 0.3, 0.1, -0.4, 0.2, -0.1, 0.5).finished());
  EXPECT_LT((se3_left_update(xi, A) - T * A).norm(), 1e-15);
}

TEST(Se3, SmallAngleMatchesFirstOrder) {
  const Eigen::Vector3d phi(1e-5, -2e-5, 3e-5);
  const Eigen::Vector3d p(0.3, -1.2, 2.0);
  EXPECT_LT((so3_exp(phi) * p - (p + phi.cross(p))).norm(), 1e-9);
}

TEST(Se3, LogNearPi) {
  const Eigen::Vector3d phi = Eigen::Vector3d(1, 2, -1).normalized() * (M_PI - 1e-7);
  EXPECT_LT((so3_log(so3_exp(phi)) - phi).norm(), 1e-6);
}

TEST(Se3, InverseAndValidity) {
  const Mat4 T = se3_exp((Vec6() << 1, 2, 3, 0.4, -0.5, 0.6).finished());
  EXPECT_LT((se3_inverse(T) * T - Mat4::Identity()).norm(), 1e-12);
  Mat4 bad = T;
  bad(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(is_valid_rigid(bad));
  bad = T;
  bad(0, 0) *= 2;
  EXPECT_FALSE(is_valid_rigid(bad));
}

TEST(Intrinsics, ScaleKeepsPixelCentres) {
  Intrinsics k{600, 600, 599.5, 339.5, 1200, 680};
  const Intrinsics h = k.scaled(0.5);
  EXPECT_EQ(h.width, 600);
  EXPECT_EQ(h.height, 340);
  EXPECT_DOUBLE_EQ(h.fx, 300);
  EXPECT_DOUBLE_EQ(h.cx, 299.5);  // still the centre of the image
  EXPECT_DOUBLE_EQ(h.cy, 169.5);
  const Intrinsics c = k.cropped(10, 20, 1180, 640);
  EXPECT_DOUBLE_EQ(c.cx, 589.5);
  EXPECT_DOUBLE_EQ(c.cy, 319.5);
  EXPECT_TRUE(c.valid());
  EXPECT_FALSE(Intrinsics{}.valid());
}

TEST(Se3, OrthonormalizeStopsConstantVelocityDrift) {
  // T_next = T_last T_prev^-1 T_last repeated: without re-projection the rotation's drift
  // from orthonormal grows geometrically (it reached 1e-4 in 40 frames in a real run).
  Mat4 prev = se3_exp((Vec6() << 0.01, 0, 0, 0.002, 0.001, 0).finished());
  Mat4 last = se3_exp((Vec6() << 0.02, 0, 0, 0.004, 0.002, 0).finished());
  prev.topLeftCorner<3, 3>() *= 1 + 1e-9;  // a small drift, as products leave
  for (int i = 0; i < 200; ++i) {
    const Mat4 next = se3_orthonormalize(last * se3_inverse(prev) * last);
    prev = last;
    last = next;
  }
  EXPECT_TRUE(is_valid_rigid(last, 1e-12));
}
