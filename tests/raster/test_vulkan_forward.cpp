// The Vulkan forward pass against the CPU backend (the reference): every output channel to
// 1e-5 relative with an absolute floor of 1e-6, and last_index exactly, on random scenes (up to
// 100k Gaussians, image sizes that are not multiples of 16, empty tiles, one huge Gaussian,
// D = 0 and D = 5, semantics on and off). Pixels where a threshold decision flips (alpha
// against 1/255, T against 1e-4, the ellipse border; the CPU's float blend may fuse
// multiply-adds) are counted and must stay under 0.1 %.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include <hierslam/rasterizer.h>

#include "random_scene.h"
#include "raster/vulkan/device_state.h"
#include "vulkan_test_device.h"

namespace hierslam {
namespace {

using testing::FloatScene;
using testing::RandomScene;
using testing::make_random_scene;

GaussianMap map_of(const FloatScene& s) {
  GaussianMap map(s.semantic_dims);
  for (size_t i = 0; i < s.log_radii.size(); ++i)
    map.add(&s.means[3 * i], s.log_radii[i], &s.colors[3 * i], s.opacity_logits[i],
            s.semantic_dims ? &s.semantics[size_t(s.semantic_dims) * i] : nullptr);
  return map;
}

Camera camera_of(const FloatScene& s) {
  Camera c;
  c.intrinsics = {s.cam.fx, s.cam.fy, s.cam.cx, s.cam.cy, s.cam.width, s.cam.height};
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) c.world_to_camera(r, k) = s.cam.R[3 * r + k];
    c.world_to_camera(r, 3) = s.cam.t[r];
  }
  return c;
}

struct Comparison {
  int pixels = 0, mismatched = 0;
  double worst = 0;  // largest |a - b| / (1e-5 |a| + 1e-6) over the matching pixels
};

bool close(float a, float b, double& ratio) {
  const double tol = 1e-5 * std::max(std::fabs(a), std::fabs(b)) + 1e-6;
  ratio = std::fabs(double(a) - double(b)) / tol;
  return ratio <= 1.0;
}

Comparison compare(const RenderResult& want, const RenderResult& got) {
  Comparison c;
  const int W = want.color.width, H = want.color.height;
  EXPECT_EQ(got.color.width, W);
  EXPECT_EQ(got.color.height, H);
  EXPECT_EQ(got.semantics.channels, want.semantics.channels);
  EXPECT_EQ(got.semantics.empty(), want.semantics.empty());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      ++c.pixels;
      bool ok = blend_record(want).last_index.at(x, y) == blend_record(got).last_index.at(x, y);
      double worst = 0, r;
      auto check = [&](const ImageF& a, const ImageF& b) {
        for (int ch = 0; ch < a.channels; ++ch) {
          ok &= close(a.at(x, y, ch), b.at(x, y, ch), r);
          worst = std::max(worst, r);
        }
      };
      check(want.color, got.color);
      check(want.depth, got.depth);
      check(want.silhouette, got.silhouette);
      check(blend_record(want).final_T, blend_record(got).final_T);
      if (!want.semantics.empty() && !got.semantics.empty()) check(want.semantics, got.semantics);
      if (ok) c.worst = std::max(c.worst, worst);
      else ++c.mismatched;
    }
  return c;
}

void expect_matches_cpu(const GaussianMap& map, const Camera& cam, bool semantics, const char* what,
                        const SemanticPixelSample& semantic_pixels = {}) {
  auto cpu = make_cpu_rasterizer();
  auto gpu = make_vulkan_rasterizer();
  RasterSettings settings;
  settings.render_semantics = semantics;
  settings.semantic_pixels = semantic_pixels;
  RasterSettings one_thread = settings;  // same images for any thread count; fast on a loaded machine
  one_thread.threads = 1;
  const RenderResult want = cpu->forward(map, cam, one_thread);
  const RenderResult got = gpu->forward(map, cam, settings);
  const Comparison c = compare(want, got);
  std::printf("%s: %zu Gaussians, %zu visible, %zu keys, %d of %d pixels differ, worst %.3f of the tolerance; "
              "cpu %.1f ms, vulkan project %.1f sort %.1f blend %.1f ms\n",
              what, map.size(), got.stats.visible, got.stats.intersections, c.mismatched, c.pixels,
              c.worst, want.stats.project_ms + want.stats.sort_ms + want.stats.blend_ms,
              got.stats.project_ms, got.stats.sort_ms, got.stats.blend_ms);
  EXPECT_LE(c.mismatched, c.pixels / 1000) << what;
  EXPECT_EQ(got.stats.gaussians, want.stats.gaussians);
  // Culling and box decisions could flip on rounding of ceil/floor at the box edge: a few.
  EXPECT_NEAR(double(got.stats.visible), double(want.stats.visible), 1 + 1e-3 * want.stats.visible) << what;
  EXPECT_NEAR(double(got.stats.intersections), double(want.stats.intersections), 1 + 1e-3 * want.stats.intersections) << what;
  EXPECT_NEAR(double(got.stats.pairs), double(want.stats.pairs), 1 + 1e-3 * want.stats.pairs) << what;
}

struct Case {
  unsigned seed;
  size_t n;
  int width, height, D;
  bool semantics;
};
// How gtest (and so ctest's test list) prints a case: its name, not its bytes.
void PrintTo(const Case& k, std::ostream* os) {
  *os << k.n << " Gaussians, " << k.width << "x" << k.height << ", D " << k.D;
}

class VulkanForwardVsCpu : public ::testing::TestWithParam<Case> {};

TEST_P(VulkanForwardVsCpu, MatchesEveryPixel) {
  HS_REQUIRE_VULKAN(ctx);
  const Case k = GetParam();
  const FloatScene s(make_random_scene(k.seed, k.n, k.width, k.height, k.D));
  char what[128];
  std::snprintf(what, sizeof what, "seed %u, %zu Gaussians, %dx%d, D %d%s", k.seed, k.n, k.width, k.height,
                k.D, k.semantics ? "" : " (semantics off)");
  expect_matches_cpu(map_of(s), camera_of(s), k.semantics, what);
}

INSTANTIATE_TEST_SUITE_P(RandomScenes, VulkanForwardVsCpu,
                         ::testing::Values(Case{1, 1, 64, 48, 0, true}, Case{2, 7, 200, 150, 0, true},
                                           Case{3, 2000, 200, 150, 0, true}, Case{4, 3000, 333, 177, 5, true},
                                           Case{5, 3000, 333, 177, 5, false}, Case{6, 20000, 333, 177, 0, true},
                                           Case{7, 100000, 200, 150, 0, true}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           const Case& k = i.param;
                           return "seed" + std::to_string(k.seed) + "_" + std::to_string(k.n) + "g_" +
                                  std::to_string(k.width) + "x" + std::to_string(k.height) + "_D" +
                                  std::to_string(k.D) + (k.semantics ? "" : "_nosem");
                         });

void add_gaussian(FloatScene& s, float x, float y, float z, float r, float logit) {
  // Camera-space position -> world (p_w = R^T (p_c - t)).
  const float pc[3] = {x - s.cam.t[0], y - s.cam.t[1], z - s.cam.t[2]};
  for (int k = 0; k < 3; ++k) s.means.push_back(s.cam.R[k] * pc[0] + s.cam.R[3 + k] * pc[1] + s.cam.R[6 + k] * pc[2]);
  s.log_radii.push_back(std::log(r));
  for (int k = 0; k < 3; ++k) s.colors.push_back(0.25f * (k + 1));
  s.opacity_logits.push_back(logit);
}

TEST(VulkanForward, OneHugeGaussianAndEmptyTiles) {
  HS_REQUIRE_VULKAN(ctx);
  const FloatScene base(make_random_scene(21, 0, 70, 50, 0));
  FloatScene huge = base;
  add_gaussian(huge, 0, 0, 1.0f, 2.0f, 0.0f);
  add_gaussian(huge, -0.5f, -0.3f, 0.8f, 0.01f, 2.0f);
  expect_matches_cpu(map_of(huge), camera_of(huge), true, "one huge Gaussian");

  FloatScene corner = base;
  add_gaussian(corner, -0.5f, -0.3f, 0.8f, 0.01f, 2.0f);
  expect_matches_cpu(map_of(corner), camera_of(corner), true, "one small Gaussian, empty tiles");
  const RenderResult r = make_vulkan_rasterizer()->forward(map_of(corner), camera_of(corner), RasterSettings{});
  int untouched = 0;
  for (float t : blend_record(r).final_T.data) untouched += (t == 1.f);
  EXPECT_GT(untouched, 70 * 50 - 200);
  EXPECT_LT(untouched, 70 * 50);
}

TEST(VulkanForward, LongTileListsAreBlendedToTheEnd) {
  // 80000 Gaussians over one tile that every pixel skips (alpha < 1/255) in front of one opaque
  // Gaussian: every pixel walks the whole list (lavapipe ends long shader loops early unless
  // the loops are short enough; this catches that).
  HS_REQUIRE_VULKAN(ctx);
  GaussianMap map(2);
  const float color[3] = {0.1f, 0.2f, 0.3f}, red[3] = {1.f, 0.f, 0.f}, sem[2] = {0.5f, -0.5f};
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.02f, 0.02f);
  for (int i = 0; i < 80000; ++i) {
    const float mean[3] = {u(rng), u(rng), 1.f + 0.5f * float(i) / 80000.f};
    map.add(mean, std::log(0.05f), color, std::log(0.003f / 0.997f), sem);  // opacity 0.003
  }
  const float back[3] = {0.f, 0.f, 3.f};
  map.add(back, std::log(0.5f), red, 10.f, sem);
  Camera cam;
  cam.intrinsics = {40, 40, 7.5, 7.5, 16, 16};
  expect_matches_cpu(map, cam, true, "80001 keys in one tile");
  const RenderResult r = make_vulkan_rasterizer()->forward(map, cam, RasterSettings{});
  EXPECT_EQ(blend_record(r).last_index.at(7, 7), 80001);
  EXPECT_NEAR(r.color.at(7, 7, 0), 0.99f, 1e-3);
}

TEST(VulkanForward, WindowedBlendMatches) {
  // The blend in windows of 37 keys per dispatch (what lavapipe needs for long lists, forced).
  HS_REQUIRE_VULKAN(ctx);
  const FloatScene s(make_random_scene(12, 3000, 133, 77, 5));
  setenv("HIERSLAM_VULKAN_PASS_KEYS", "37", 1);
  expect_matches_cpu(map_of(s), camera_of(s), true, "windows of 37 keys");
  unsetenv("HIERSLAM_VULKAN_PASS_KEYS");
}

TEST(VulkanForward, StagingTransfersMatch) {
  // Every buffer unmapped: uploads, downloads and growth go through staging copies (the path of
  // GPUs without host-visible device memory).
  HS_REQUIRE_VULKAN(ctx);
  FloatScene s(make_random_scene(13, 4000, 150, 90, 3));
  setenv("HIERSLAM_VULKAN_FORCE_STAGING", "1", 1);
  auto staged = vk::Context::create("");
  unsetenv("HIERSLAM_VULKAN_FORCE_STAGING");
  EXPECT_TRUE(staged->info().force_staging);
  vk::DeviceMap dm(staged);
  GaussianMap map = map_of(s);
  dm.sync(map);
  const float mean[3] = {0, 0, 2}, color[3] = {1, 1, 1}, sem[3] = {1, 2, 3};
  for (int i = 0; i < 20000; ++i) map.add(mean, -2.f, color, 0.f, sem);  // grows: kept prefix
  dm.sync(map);
  std::vector<float> back(map.size() * 3);
  dm.means.download(back.data(), back.size() * 4);
  EXPECT_EQ(0, std::memcmp(back.data(), map.means(), back.size() * 4));

  setenv("HIERSLAM_VULKAN_FORCE_STAGING", "1", 1);
  expect_matches_cpu(map_of(s), camera_of(s), true, "staging transfers");
  unsetenv("HIERSLAM_VULKAN_FORCE_STAGING");
}

TEST(VulkanForward, EmptyMapAndNothingVisible) {
  HS_REQUIRE_VULKAN(ctx);
  auto gpu = make_vulkan_rasterizer();
  Camera cam;
  cam.intrinsics = {100, 100, 31.5, 23.5, 64, 48};
  GaussianMap empty(3);
  const RenderResult e = gpu->forward(empty, cam, RasterSettings{});
  EXPECT_EQ(e.stats.intersections, 0u);
  for (float t : blend_record(e).final_T.data) EXPECT_EQ(t, 1.f);
  for (float s : e.semantics.data) EXPECT_EQ(s, 0.f);
  EXPECT_EQ(e.semantics.channels, 3);

  GaussianMap map(0);
  const float mean[3] = {0, 0, 2}, color[3] = {0.2f, 0.4f, 0.6f};
  map.add(mean, std::log(0.2f), color, 10.f);
  const RenderResult one = gpu->forward(map, cam, RasterSettings{});
  EXPECT_NEAR(one.color.at(31, 23, 1), 0.4f * 0.99f, 1e-3);
  EXPECT_EQ(blend_record(one).last_index.at(31, 23), 1);
  EXPECT_EQ(one.stats.visible, 1u);
  cam.world_to_camera(2, 3) = -3;  // behind the camera
  const RenderResult behind = gpu->forward(map, cam, RasterSettings{});
  EXPECT_EQ(behind.stats.visible, 0u);
  for (float s : behind.silhouette.data) EXPECT_EQ(s, 0.f);

  cam.world_to_camera(0, 0) = std::nan("");
  EXPECT_THROW(gpu->forward(map, cam, RasterSettings{}), Error);
}

TEST(VulkanForward, RepeatedRendersAreBitwiseIdentical) {
  HS_REQUIRE_VULKAN(ctx);
  const FloatScene s(make_random_scene(8, 5000, 150, 100, 2));
  const GaussianMap map = map_of(s);
  auto gpu = make_vulkan_rasterizer();
  const RenderResult a = gpu->forward(map, camera_of(s), RasterSettings{});
  const RenderResult b = gpu->forward(map, camera_of(s), RasterSettings{});
  EXPECT_EQ(a.color.data, b.color.data);
  EXPECT_EQ(a.semantics.data, b.semantics.data);
  EXPECT_EQ(blend_record(a).last_index.data, blend_record(b).last_index.data);
}

TEST(VulkanForward, ResidentMapUploadsOnlyWhatChanged) {
  HS_REQUIRE_VULKAN(ctx);
  FloatScene s(make_random_scene(9, 30000, 64, 48, 4));
  GaussianMap map = map_of(s);
  vk::DeviceMap dm(ctx);
  dm.sync(map);
  const size_t full = map.parameter_bytes();
  EXPECT_EQ(dm.last_upload_bytes(), full);
  dm.sync(map);  // a tracking iteration: same map
  EXPECT_EQ(dm.last_upload_bytes(), 0u);
  // Appending Gaussians sends only the tail chunks of each buffer.
  const float mean[3] = {0, 0, 2}, color[3] = {1, 1, 1}, sem[4] = {1, 2, 3, 4};
  for (int i = 0; i < 10; ++i) map.add(mean, -2.f, color, 0.f, sem);
  dm.sync(map);
  EXPECT_GT(dm.last_upload_bytes(), 0u);
  EXPECT_LE(dm.last_upload_bytes(), 5 * 2 * vk::DeviceMap::kChunkBytes);
  // One changed Gaussian: one chunk of one buffer.
  map.colors()[3 * 1000] = 0.5f;
  dm.sync(map);
  EXPECT_LE(dm.last_upload_bytes(), vk::DeviceMap::kChunkBytes);
  EXPECT_GT(dm.last_upload_bytes(), 0u);
  // What the device holds is the map.
  std::vector<float> back(map.size() * 3);
  dm.colors.download(back.data(), back.size() * 4);
  EXPECT_EQ(0, std::memcmp(back.data(), map.colors(), back.size() * 4));
  std::vector<float> sem_back(map.size() * 4);
  dm.semantics.download(sem_back.data(), sem_back.size() * 4);
  EXPECT_EQ(0, std::memcmp(sem_back.data(), map.semantics(), sem_back.size() * 4));
}

TEST(VulkanForward, SemanticsOnSampledPixelsMatchCpu) {
  // RasterSettings::semantic_pixels: both backends draw the same set (the same hash) and blend
  // the semantic channels there alone, 0 elsewhere.
  HS_REQUIRE_VULKAN(ctx);
  const FloatScene s(make_random_scene(4, 3000, 333, 177, 5));
  expect_matches_cpu(map_of(s), camera_of(s), true, "sampled semantic pixels", {333 * 177 / 5, 3, 1});
  auto gpu = make_vulkan_rasterizer();
  RasterSettings settings;
  settings.semantic_pixels = {333 * 177 / 5, 3, 1};
  const RenderResult r = gpu->forward(map_of(s), camera_of(s), settings);
  size_t zero_pixels = 0;
  for (int y = 0; y < 177; ++y)
    for (int x = 0; x < 333; ++x) zero_pixels += r.semantics.at(x, y, 0) == 0.f && r.silhouette.at(x, y) > 0.5f;
  EXPECT_GT(zero_pixels, size_t(333 * 177 / 4)) << "the pixels outside the set were blended";
}

}  // namespace
}  // namespace hierslam
