// The tiled CPU forward pass against the brute-force reference, and its determinism.
#include <gtest/gtest.h>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

#include "brute_force.h"
#include "raster/cpu/blend_dispatch.h"
#include "raster/raster_state.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

// The double scene with every value rounded to float, so that both sides see the same inputs.
RandomScene rounded(RandomScene s) {
  for (auto* v : {&s.means, &s.log_radii, &s.colors, &s.opacity_logits, &s.semantics})
    for (double& x : *v) x = double(float(x));
  for (double& x : s.cam.R) x = double(float(x));
  for (double& x : s.cam.t) x = double(float(x));
  s.cam.fx = float(s.cam.fx), s.cam.fy = float(s.cam.fy);
  s.cam.cx = float(s.cam.cx), s.cam.cy = float(s.cam.cy);
  s.cam.near_plane = float(s.cam.near_plane);
  return s;
}

struct Comparison {
  int pixels = 0, mismatched = 0, mismatched_not_marginal = 0;
  double max_error_elsewhere = 0;
};

Comparison compare(const RandomScene& ds, const cpu::ForwardImages<float>& f, const BruteForceImages& b) {
  Comparison c;
  const int W = ds.cam.width, H = ds.cam.height, D = ds.semantic_dims;
  c.pixels = W * H;
  for (int py = 0; py < H; ++py)
    for (int px = 0; px < W; ++px) {
      const int p = py * W + px;
      double err = 0;
      const auto add = [&](double tiled, double ref) {
        err = std::max(err, std::abs(tiled - ref) / std::max(1.0, std::abs(ref)));
      };
      for (int ch = 0; ch < 3; ++ch) add(f.color.at(px, py, ch), b.color[3 * p + ch]);
      add(f.depth.at(px, py), b.depth[p]);
      add(f.silhouette.at(px, py), b.silhouette[p]);
      add(f.final_T.at(px, py), b.final_T[p]);
      for (int d = 0; d < D; ++d) add(f.semantics.at(px, py, d), b.semantics[size_t(D) * p + d]);
      if (err > 1e-5) {
        ++c.mismatched;
        if (!b.marginal[p]) ++c.mismatched_not_marginal;
      } else {
        c.max_error_elsewhere = std::max(c.max_error_elsewhere, err);
      }
    }
  return c;
}

cpu::ForwardImages<float> tiled_render(const FloatScene& fs, bool semantics, int threads,
                                       cpu::ForwardState<float>* state_out = nullptr) {
  cpu::ForwardState<float> state;
  cpu::ForwardImages<float> images;
  cpu::render_forward(fs.view(), fs.cam, semantics, threads, state, images);
  if (state_out) *state_out = std::move(state);
  return images;
}

}  // namespace

struct ForwardCase { unsigned seed; size_t gaussians; int width, height, D; };
// How gtest (and so ctest's test list) prints a case: its size, not its bytes.
void PrintTo(const ForwardCase& c, std::ostream* os) {
  *os << c.gaussians << " Gaussians, " << c.width << "x" << c.height << ", D " << c.D;
}

class CpuForwardVsBruteForce : public ::testing::TestWithParam<ForwardCase> {};

TEST_P(CpuForwardVsBruteForce, MatchesEveryPixel) {
  const ForwardCase fc = GetParam();
  const RandomScene ds = rounded(make_random_scene(fc.seed, fc.gaussians, fc.width, fc.height, fc.D));
  const FloatScene fs(ds);
  cpu::ForwardState<float> state;
  const auto tiled = tiled_render(fs, true, 2, &state);
  const auto ref = brute_force_render(ds);
  const Comparison c = compare(ds, tiled, ref);
  EXPECT_GT(tiled.pairs, size_t(fc.width * fc.height)) << "scene too sparse to test much";
  EXPECT_EQ(c.mismatched_not_marginal, 0) << "pixels that differ without a marginal threshold";
  EXPECT_LT(c.mismatched, std::max(1, c.pixels / 1000)) << "flipped pixels over 0.1 %";
  EXPECT_LE(c.max_error_elsewhere, 1e-5);
  // Every case includes culled Gaussians (behind the camera / near plane).
  EXPECT_LT(state.proj.visible, fc.gaussians);
}

INSTANTIATE_TEST_SUITE_P(
    RandomScenes, CpuForwardVsBruteForce,
    ::testing::Values(ForwardCase{1, 300, 67, 45, 0}, ForwardCase{2, 500, 64, 48, 3},
                      ForwardCase{3, 800, 50, 37, 0}, ForwardCase{4, 200, 16, 16, 2},
                      ForwardCase{5, 1500, 97, 61, 1}, ForwardCase{6, 2000, 33, 129, 0},
                      ForwardCase{8, 700, 48, 40, 26}, ForwardCase{9, 500, 40, 33, 70}),
    [](const ::testing::TestParamInfo<ForwardCase>& i) {
      const ForwardCase& c = i.param;
      return "seed" + std::to_string(c.seed) + "_" + std::to_string(c.gaussians) + "g_" +
             std::to_string(c.width) + "x" + std::to_string(c.height) + "_D" + std::to_string(c.D);
    });

TEST(CpuForward, BitwiseIdenticalRunToRunAndAcrossThreads) {
  const FloatScene fs(make_random_scene(11, 3000, 160, 120, 4));
  const auto a = tiled_render(fs, true, 2);
  const auto b = tiled_render(fs, true, 2);
  const auto c = tiled_render(fs, true, 1);
  EXPECT_EQ(a.color.data, b.color.data);
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_EQ(a.semantics.data, b.semantics.data);
  EXPECT_EQ(a.last_index.data, b.last_index.data);
  // Each tile is blended by one thread in a fixed order, so threads change nothing at all
  // (the issue allows 1e-6; we hold the stronger property).
  EXPECT_EQ(a.color.data, c.color.data);
  EXPECT_EQ(a.depth.data, c.depth.data);
  EXPECT_EQ(a.silhouette.data, c.silhouette.data);
  EXPECT_EQ(a.semantics.data, c.semantics.data);
  EXPECT_EQ(a.pairs, c.pairs);
}

TEST(CpuForward, SemanticsOnlyWhenAsked) {
  const FloatScene fs(make_random_scene(12, 400, 40, 30, 5));
  const auto with = tiled_render(fs, true, 2);
  const auto without = tiled_render(fs, false, 2);
  EXPECT_EQ(with.semantics.channels, 5);
  EXPECT_TRUE(without.semantics.empty());
  EXPECT_EQ(with.color.data, without.color.data);
}

TEST(CpuForward, PublicInterfaceOnMap) {
  // An opaque Gaussian straight ahead covers the centre pixel with alpha 0.99.
  GaussianMap map(2);
  const float mean[3] = {0, 0, 2}, color[3] = {0.2f, 0.4f, 0.6f}, sem[2] = {1, -1};
  map.add(mean, std::log(0.2f), color, 10.f, sem);
  Camera cam;
  cam.intrinsics = {100, 100, 31.5, 23.5, 64, 48};
  auto raster = make_cpu_rasterizer();
  const RenderResult r = raster->forward(map, cam, RasterSettings{});
  EXPECT_NEAR(r.color.at(31, 23, 1), 0.4f * 0.99f, 1e-3);
  EXPECT_NEAR(r.depth.at(31, 23), 2.0f * 0.99f, 1e-3);
  EXPECT_NEAR(r.silhouette.at(31, 23), 0.99f, 1e-3);
  EXPECT_NEAR(r.semantics.at(31, 23, 1), -0.99f, 1e-3);
  EXPECT_EQ(blend_record(r).last_index.at(31, 23), 1);
  EXPECT_EQ(r.stats.visible, 1u);
  EXPECT_EQ(r.silhouette.at(0, 0), 0.f);  // outside the 3-sigma ellipse (radius 30 px)

  // Behind the camera: nothing is drawn.
  cam.world_to_camera(2, 3) = -3;
  const RenderResult behind = raster->forward(map, cam, RasterSettings{});
  EXPECT_EQ(behind.stats.visible, 0u);
  for (float s : behind.silhouette.data) EXPECT_EQ(s, 0.f);

  // Empty map.
  GaussianMap empty(0);
  const RenderResult e = raster->forward(empty, cam, RasterSettings{});
  EXPECT_EQ(e.stats.intersections, 0u);
  for (float t : blend_record(e).final_T.data) EXPECT_EQ(t, 1.f);
}

TEST(CpuForward, RejectsBadCamera) {
  GaussianMap map(0);
  Camera cam;
  auto raster = make_cpu_rasterizer();
  EXPECT_THROW(raster->forward(map, cam, RasterSettings{}), std::runtime_error);  // no intrinsics
  cam.intrinsics = {100, 100, 31.5, 23.5, 64, 48};
  cam.world_to_camera(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(raster->forward(map, cam, RasterSettings{}), std::runtime_error);
}

namespace {
void add_gaussian(RandomScene& s, double x, double y, double z, double r, double logit) {
  const double pc[3] = {x - s.cam.t[0], y - s.cam.t[1], z - s.cam.t[2]};
  for (int k = 0; k < 3; ++k)
    s.means.push_back(double(float(s.cam.R[k] * pc[0] + s.cam.R[3 + k] * pc[1] + s.cam.R[6 + k] * pc[2])));
  s.log_radii.push_back(double(float(std::log(r))));
  for (int k = 0; k < 3; ++k) s.colors.push_back(0.25 * (k + 1));
  s.opacity_logits.push_back(logit);
}
}  // namespace

TEST(CpuForward, OneHugeGaussianAndEmptyTiles) {
  // One Gaussian covering the whole image over a small one: every tile is touched.
  const RandomScene base = rounded(make_random_scene(21, 0, 70, 50, 0));
  RandomScene s = base;
  add_gaussian(s, 0, 0, 1.0, 2.0, 0.0);
  add_gaussian(s, -0.5, -0.3, 0.8, 0.01, 2.0);
  const auto tiled = tiled_render(FloatScene(s), true, 2);
  EXPECT_EQ(compare(s, tiled, brute_force_render(s)).mismatched, 0);
  EXPECT_GT(tiled.silhouette.at(69, 49), 0.f);

  // A lone small Gaussian in a corner leaves the other tiles empty: T stays 1 there.
  RandomScene corner = base;
  add_gaussian(corner, -0.5, -0.3, 0.8, 0.01, 2.0);
  const auto e = tiled_render(FloatScene(corner), true, 2);
  EXPECT_EQ(compare(corner, e, brute_force_render(corner)).mismatched, 0);
  int untouched = 0;
  for (float t : e.final_T.data) untouched += (t == 1.f);
  EXPECT_GT(untouched, 70 * 50 - 200);
  EXPECT_LT(untouched, 70 * 50);
}

TEST(CpuForward, EveryCompiledVariantMatchesBruteForce) {
  // The float blends exist once per instruction set; each one this processor runs must agree.
  const RandomScene ds = rounded(make_random_scene(7, 1200, 75, 53, 3));
  const auto ref = brute_force_render(ds);
  const std::string chosen = cpu::blend_variant();
  for (const std::string& variant : cpu::available_blend_variants()) {
    SCOPED_TRACE(variant);
    cpu::set_blend_variant(variant);
    const auto tiled = tiled_render(FloatScene(ds), true, 2);
    const Comparison c = compare(ds, tiled, ref);
    EXPECT_EQ(c.mismatched_not_marginal, 0);
    EXPECT_LE(c.max_error_elsewhere, 1e-5);
  }
  cpu::set_blend_variant(chosen);
  // The public names of the same switch (rasterizer.h), and its error.
  EXPECT_EQ(cpu_simd_variants(), cpu::available_blend_variants());
  EXPECT_EQ(cpu_simd_variant(), chosen);
  try {
    set_cpu_simd_variant("no-such-isa");
    ADD_FAILURE() << "no error";
  } catch (const hierslam::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'no-such-isa' is not available"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sse2"), std::string::npos) << e.what();
  }
}

TEST(CpuForward, SemanticsOnSampledPixelsOnlyInEveryCompiledVariant) {
  // RasterSettings::semantic_pixels: the semantic channels at the set's pixels are those of the
  // full render, 0 elsewhere; colour, depth, silhouette and the blend record do not change. One
  // and two blocks of 16 channels, the double reference and every float variant.
  for (const int D : {3, 20}) {
    SCOPED_TRACE("D " + std::to_string(D));
    const RandomScene ds = rounded(make_random_scene(13, 900, 75, 53, D));
    const auto set = raster::SemanticPixelSet::of({75 * 53 / 4, 9, 2}, 75, 53);
    size_t in_set = 0;
    for (uint32_t p = 0; p < 75 * 53; ++p) in_set += set.contains(p);
    ASSERT_GT(in_set, size_t(75 * 53 / 6));
    ASSERT_LT(in_set, size_t(75 * 53 / 3));

    const auto check = [&](const auto& full, const auto& sampled, double tolerance) {
      EXPECT_EQ(sampled.color.data, full.color.data);
      EXPECT_EQ(sampled.depth.data, full.depth.data);
      EXPECT_EQ(sampled.silhouette.data, full.silhouette.data);
      EXPECT_EQ(sampled.final_T.data, full.final_T.data);
      EXPECT_EQ(sampled.last_index.data, full.last_index.data);
      ASSERT_EQ(sampled.semantics.channels, D);
      int wrong = 0, nonzero = 0;
      for (int y = 0; y < 53; ++y)
        for (int x = 0; x < 75; ++x)
          for (int d = 0; d < D; ++d) {
            const double want = set.contains(uint32_t(y * 75 + x)) ? double(full.semantics.at(x, y, d)) : 0.0;
            const double got = sampled.semantics.at(x, y, d);
            wrong += std::abs(got - want) > tolerance * (1 + std::abs(want));
            nonzero += got != 0;
          }
      EXPECT_EQ(wrong, 0);
      EXPECT_GT(nonzero, int(in_set) * D / 2) << "the set's pixels were not rendered";
    };

    cpu::ForwardState<double> state;
    cpu::ForwardImages<double> full, sampled;
    cpu::render_forward(ds.view(), ds.cam, true, 2, state, full);
    cpu::render_forward(ds.view(), ds.cam, true, 2, state, sampled, set);
    check(full, sampled, 0.0);  // the same sums in the same order

    const std::string chosen = cpu::blend_variant();
    for (const std::string& variant : cpu::available_blend_variants()) {
      SCOPED_TRACE(variant);
      cpu::set_blend_variant(variant);
      const FloatScene fs(ds);
      cpu::ForwardState<float> fstate;
      cpu::ForwardImages<float> ffull, fsampled;
      cpu::render_forward(fs.view(), fs.cam, true, 2, fstate, ffull);
      cpu::render_forward(fs.view(), fs.cam, true, 2, fstate, fsampled, set);
      check(ffull, fsampled, 1e-6);
    }
    cpu::set_blend_variant(chosen);
  }
}

TEST(CpuForward, SemanticPixelSetDrawsAboutTheCountAskedInWholeTiles) {
  const int W = 630, H = 470;  // 40 x 30 tiles, the last column and row partial
  const auto every = raster::SemanticPixelSet::of({0, 1, 0}, W, H);
  EXPECT_TRUE(every.every_pixel());
  EXPECT_TRUE(raster::SemanticPixelSet::of({W * H, 1, 0}, W, H).every_pixel());  // covers the view
  const int n = W * H / 10;
  const auto a = raster::SemanticPixelSet::of({n, 1, 0}, W, H);
  const auto b = raster::SemanticPixelSet::of({n, 1, 1}, W, H);  // the next iteration
  size_t in_a = 0, in_both = 0;
  for (uint32_t p = 0; p < uint32_t(W * H); ++p) {
    in_a += a.contains(p);
    in_both += a.contains(p) && b.contains(p);
    // A pixel is in the set with its whole tile.
    const uint32_t x = p % W, y = p / W;
    ASSERT_EQ(a.contains(p), a.contains_tile(y / 16 * 40 + x / 16)) << "pixel " << p;
  }
  // Binomial(1200 tiles, 0.1): standard deviation 10.4 tiles, 2660 pixels; 5 sigma.
  EXPECT_NEAR(double(in_a), double(n), 13300.0);
  // Independent sets share about 1 % of the pixels (2960); the same set would share 10 %.
  EXPECT_LT(in_both, size_t(9000)) << "consecutive iterations should draw nearly independent sets";
}
