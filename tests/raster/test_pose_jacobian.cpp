// The forward-mode pose Jacobian: each of its 30 per-pixel derivatives against central finite
// differences of the forward pass under exp(+-eps e_k) T_cw (double), its contraction with
// output weights against the backward pass's pose gradient, float against double, the pixel
// stride, thread independence and the public Rasterizer interface.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include <hierslam/rasterizer.h>
#include <hierslam/se3.h>

#include "random_scene.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

constexpr int JW = cpu::kPoseJacobianWidth;

Mat4 pose_of(const cpu::CameraParams<double>& cam) {
  Mat4 T = Mat4::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T(r, c) = cam.R[3 * r + c];
    T(r, 3) = cam.t[r];
  }
  return T;
}

void set_pose(cpu::CameraParams<double>& cam, const Mat4& T) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) cam.R[3 * r + c] = T(r, c);
    cam.t[r] = T(r, 3);
  }
}

template <typename S, typename Scene>
Image<S> jacobian_of(const Scene& s, int stride, int threads, cpu::ForwardImages<S>* images = nullptr,
                     cpu::ForwardState<S>* state_out = nullptr) {
  cpu::ForwardState<S> state;
  cpu::ForwardImages<S> im;
  cpu::render_forward(s.view(), s.cam, false, threads, state, im);
  Image<S> J;
  cpu::pose_jacobian(s.view(), state.proj, state.bins, s.cam, im.last_index, stride, J, threads);
  if (images) *images = std::move(im);
  if (state_out) *state_out = std::move(state);
  return J;
}

cpu::ForwardImages<double> render(const RandomScene& s) {
  cpu::ForwardState<double> state;
  cpu::ForwardImages<double> im;
  cpu::render_forward(s.view(), s.cam, false, 1, state, im);
  return im;
}

// The 5 channels of a pixel of a forward render, in the Jacobian's order.
double channel(const cpu::ForwardImages<double>& im, int x, int y, int c) {
  if (c < 3) return im.color.at(x, y, c);
  return c == 3 ? im.depth.at(x, y) : im.silhouette.at(x, y);
}

}  // namespace

TEST(PoseJacobian, MatchesFiniteDifferencesPerPixel) {
  for (unsigned seed : {31u, 32u, 33u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomScene s = make_random_scene(seed, 40, 36, 28, 0);
    const Image<double> J = jacobian_of<double>(s, 1, 2);
    const Mat4 T = pose_of(s.cam);
    const double eps = 1e-6;
    int compared = 0, nonzero = 0, failed = 0;
    std::string first;
    for (int k = 0; k < 6; ++k) {
      Vec6 xi = Vec6::Zero();
      xi[k] = eps;
      set_pose(s.cam, se3_exp(xi) * T);
      const auto up = render(s);
      set_pose(s.cam, se3_exp(-xi) * T);
      const auto down = render(s);
      set_pose(s.cam, T);
      for (int y = 0; y < s.cam.height; ++y)
        for (int x = 0; x < s.cam.width; ++x)
          for (int c = 0; c < cpu::kPoseJacobianChannels; ++c) {
            const double fd = (channel(up, x, y, c) - channel(down, x, y, c)) / (2 * eps);
            const double a = J.at(x, y, 6 * c + k);
            ++compared;
            if (std::abs(a) > 1e-9) ++nonzero;
            if (std::abs(a - fd) > 1e-6 + 1e-5 * std::max(std::abs(a), std::abs(fd))) {
              if (!failed)
                first = "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") channel " +
                        std::to_string(c) + " xi_" + std::to_string(k) + ": analytic " +
                        std::to_string(a) + " vs fd " + std::to_string(fd);
              ++failed;
            }
          }
    }
    EXPECT_EQ(failed, 0) << failed << " of " << compared << " differ; first " << first;
    EXPECT_GT(nonzero, compared / 4) << "the scene must exercise the Jacobian";
  }
}

TEST(PoseJacobian, ContractionEqualsBackwardPoseGradient) {
  // For L = sum_p g_p . (C, D, S)_p, the backward pass gives dL/dxi; the Jacobian gives the
  // same as sum_p g_p . J_p.
  for (unsigned seed : {41u, 42u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const RandomScene s = make_random_scene(seed, 300, 64, 48, 0);
    cpu::ForwardImages<double> im;
    cpu::ForwardState<double> state;
    const Image<double> J = jacobian_of<double>(s, 1, 2, &im, &state);

    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    Image<double> gc(s.cam.width, s.cam.height, 3), gd(s.cam.width, s.cam.height, 1),
        gs(s.cam.width, s.cam.height, 1), gh;
    for (double& v : gc.data) v = u(rng);
    for (double& v : gd.data) v = u(rng);
    for (double& v : gs.data) v = u(rng);
    cpu::ParamGradients<double> grads;
    cpu::render_backward(s.view(), s.cam, state, im.final_T, im.last_index, {&gc, &gd, &gs, &gh},
                         grads, 2);

    double contracted[6] = {0, 0, 0, 0, 0, 0};
    for (int y = 0; y < s.cam.height; ++y)
      for (int x = 0; x < s.cam.width; ++x) {
        const double g[5] = {gc.at(x, y, 0), gc.at(x, y, 1), gc.at(x, y, 2), gd.at(x, y), gs.at(x, y)};
        for (int c = 0; c < 5; ++c)
          for (int k = 0; k < 6; ++k) contracted[k] += g[c] * J.at(x, y, 6 * c + k);
      }
    for (int k = 0; k < 6; ++k)
      EXPECT_NEAR(contracted[k], grads.pose[k], 1e-9 * (1 + std::abs(grads.pose[k]))) << "xi_" << k;
    EXPECT_GT(std::abs(grads.pose[0]) + std::abs(grads.pose[5]), 1e-3);
  }
}

TEST(PoseJacobian, FloatMatchesDouble) {
  const RandomScene ds = make_random_scene(51, 600, 80, 60, 0);
  const FloatScene fs(ds);
  const Image<double> Jd = jacobian_of<double>(ds, 1, 2);
  const Image<float> Jf = jacobian_of<float>(fs, 1, 2);
  ASSERT_EQ(Jf.data.size(), Jd.data.size());
  // Per channel and twist component, against the largest magnitude of that column.
  for (int col = 0; col < JW; ++col) {
    double scale = 0;
    for (size_t p = 0; p < Jd.pixels(); ++p) scale = std::max(scale, std::abs(Jd.data[p * JW + col]));
    int bad = 0;
    for (size_t p = 0; p < Jd.pixels(); ++p) {
      const double d = Jd.data[p * JW + col], f = Jf.data[p * JW + col];
      if (std::abs(f - d) > 1e-3 * scale + 1e-4 * std::abs(d)) ++bad;
    }
    EXPECT_LE(bad, int(Jd.pixels() / 1000)) << "column " << col << " (scale " << scale << ")";
  }
}

TEST(PoseJacobian, StrideComputesTheGridPixelsOnly) {
  const RandomScene s = make_random_scene(61, 300, 70, 50, 0);
  const Image<double> full = jacobian_of<double>(s, 1, 2);
  const Image<double> strided = jacobian_of<double>(s, 3, 2);
  int grid_nonzero = 0;
  for (int y = 0; y < s.cam.height; ++y)
    for (int x = 0; x < s.cam.width; ++x)
      for (int j = 0; j < JW; ++j) {
        const bool on_grid = x % 3 == 0 && y % 3 == 0;
        ASSERT_EQ(strided.at(x, y, j), on_grid ? full.at(x, y, j) : 0.0) << x << ", " << y << ", " << j;
        if (on_grid && full.at(x, y, j) != 0) ++grid_nonzero;
      }
  EXPECT_GT(grid_nonzero, 100);
}

TEST(PoseJacobian, SameBitsForAnyThreadCount) {
  const FloatScene fs(make_random_scene(71, 800, 96, 64, 0));
  const Image<float> one = jacobian_of<float>(fs, 1, 1);
  const Image<float> two = jacobian_of<float>(fs, 1, 2);
  EXPECT_EQ(one.data, two.data);
}

TEST(PoseJacobian, PublicInterfaceAgreesWithBackward) {
  const RandomScene ds = make_random_scene(81, 500, 72, 54, 0);
  GaussianMap map;
  for (size_t i = 0; i < ds.size(); ++i) {
    const float m[3] = {float(ds.means[3 * i]), float(ds.means[3 * i + 1]), float(ds.means[3 * i + 2])};
    const float c[3] = {float(ds.colors[3 * i]), float(ds.colors[3 * i + 1]), float(ds.colors[3 * i + 2])};
    map.add(m, float(ds.log_radii[i]), c, float(ds.opacity_logits[i]));
  }
  Camera camera;
  camera.intrinsics = {ds.cam.fx, ds.cam.fy, ds.cam.cx, ds.cam.cy, ds.cam.width, ds.cam.height};
  camera.world_to_camera = pose_of(ds.cam);
  RasterSettings settings;
  settings.render_semantics = false;
  auto raster = make_cpu_rasterizer();
  const RenderResult r = raster->forward(map, camera, settings);
  const PoseJacobian J = raster->pose_jacobian(map, camera, settings, r);
  ASSERT_EQ(J.image.width, camera.intrinsics.width);
  ASSERT_EQ(J.image.height, camera.intrinsics.height);
  ASSERT_EQ(J.image.channels, PoseJacobian::kWidth);
  EXPECT_EQ(J.stride, 1);

  // dL/dxi of L = sum of depth + 0.5 * sum of red.
  RenderGradInput grad;
  grad.depth = ImageF(J.image.width, J.image.height, 1, 1.f);
  grad.color = ImageF(J.image.width, J.image.height, 3, 0.f);
  for (size_t p = 0; p < grad.color.pixels(); ++p) grad.color.data[3 * p] = 0.5f;
  const MapGradients g = raster->backward(map, camera, settings, r, grad);
  double contracted[6] = {0, 0, 0, 0, 0, 0};
  for (int y = 0; y < J.image.height; ++y)
    for (int x = 0; x < J.image.width; ++x)
      for (int k = 0; k < 6; ++k) contracted[k] += J.at(x, y)[18 + k] + 0.5 * J.at(x, y)[k];
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(contracted[k], g.pose[k], 2e-3 * (1 + std::abs(g.pose[k]))) << "xi_" << k;

  const PoseJacobian Js = raster->pose_jacobian(map, camera, settings, r, 4);
  EXPECT_EQ(Js.stride, 4);
  EXPECT_EQ(Js.at(8, 4)[3], J.at(8, 4)[3]);
  EXPECT_EQ(Js.at(9, 4)[3], 0.f);
}
