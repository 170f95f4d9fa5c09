// Every gradient of the Vulkan backend's backward pass (blend_backward, project_backward,
// pose_reduce) against the CPU backend, in the three ways the device sums the tile's pixels
// (float atomics, the compare-and-swap fallback, deterministic per-slot records), and the pose
// Jacobian. Random scenes with every channel's output gradient random, including sizes that
// are not multiples of 16, empty tiles, one huge Gaussian, D = 0 and D = 5, up to 100k
// Gaussians. Skips when there is no Vulkan device.
//
// Pixels where a threshold decision may differ between the backends ("flipped") are found from
// the two forward passes and the CPU's lists: a pixel whose forward outputs (colour, depth,
// silhouette, final T, last index) differ beyond the forward tolerance, or where a blended
// pair's alpha lies within 1e-5 (relative) of the 0.99 clamp (a clamp decision changes the
// gradient but not the image). They must stay under 0.1 % of the pixels, and their output
// gradients are set to zero for BOTH backends, which removes exactly their contributions from
// every Gaussian's sum (a pixel's share of any gradient is linear in its output gradient), so
// everything else is compared in full.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

#include "raster/raster_state.h"
#include "mixed_tile_sample.h"
#include "random_scene.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

// One Vulkan rasterizer for the whole file: pipelines are built once.
Rasterizer* vulkan(std::string& why) {
  static std::unique_ptr<Rasterizer> r;
  static std::string error;
  static bool tried = false;
  if (!tried) {
    tried = true;
    try {
      r = make_vulkan_rasterizer("");
    } catch (const Error& e) {
      error = e.what();
    }
  }
  why = error;
  return r.get();
}

#define VULKAN_OR_SKIP(var)                                        \
  std::string why_;                                                \
  Rasterizer* var = vulkan(why_);                                  \
  if (!var) GTEST_SKIP() << "no Vulkan device: " << why_

// The environment switches of the backward pass, set for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (value) setenv(name, value, 1);
    else unsetenv(name);
  }
  ~ScopedEnv() { unsetenv(name_); }

 private:
  const char* name_;
};

enum class Mode { Atomic, Cas, Deterministic, Passes };
const char* mode_name(Mode m) {
  return m == Mode::Atomic ? "atomic" : m == Mode::Cas ? "cas" : m == Mode::Deterministic ? "deterministic" : "deterministic in windows of 37 keys";
}

struct Scene {
  FloatScene fs;
  GaussianMap map;
  Camera camera;
  explicit Scene(const RandomScene& s) : fs(s), map(s.semantic_dims) {
    for (size_t i = 0; i < fs.log_radii.size(); ++i)
      map.add(&fs.means[3 * i], fs.log_radii[i], &fs.colors[3 * i], fs.opacity_logits[i],
              fs.semantic_dims ? &fs.semantics[size_t(fs.semantic_dims) * i] : nullptr);
    Intrinsics& k = camera.intrinsics;
    k.fx = fs.cam.fx, k.fy = fs.cam.fy, k.cx = fs.cam.cx, k.cy = fs.cam.cy;
    k.width = fs.cam.width, k.height = fs.cam.height;
    camera.world_to_camera = Mat4::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) camera.world_to_camera(r, c) = fs.cam.R[3 * r + c];
      camera.world_to_camera(r, 3) = fs.cam.t[r];
    }
  }
};

enum Extra : unsigned {
  kHuge = 1,      // one Gaussian covering the whole image
  kFine = 2,      // radii / 5 (at most 2 cm, 1 mm near the camera), opacity logits - 2: many
                  // layers contribute to every pixel, instead of a few large opaque ones
  kLeftOnly = 4,  // only small Gaussians left of the optical axis, not near it: empty tiles
};

/// A random scene (random_scene.h) with the extras asked for.
RandomScene scene_with(unsigned seed, size_t n, int w, int h, int D, unsigned extra) {
  RandomScene s = make_random_scene(seed, n, w, h, D);
  const auto z_cam = [&](size_t i) {
    const double* m = &s.means[3 * i];
    return s.cam.R[6] * m[0] + s.cam.R[7] * m[1] + s.cam.R[8] * m[2] + s.cam.t[2];
  };
  if (extra & kFine) {
    for (size_t i = 0; i < s.size(); ++i) {
      double& l = s.log_radii[i];
      l = std::min(l + std::log(0.2), std::log(0.02));
      if (z_cam(i) < 0.3) l = std::log(1e-3);  // near the near plane: keep them, but small
      s.opacity_logits[i] -= 2.0;
    }
  }
  if (extra & kLeftOnly) {
    RandomScene kept = s;
    kept.means.clear(), kept.log_radii.clear(), kept.colors.clear();
    kept.opacity_logits.clear(), kept.semantics.clear();
    for (size_t i = 0; i < s.size(); ++i) {
      const double* m = &s.means[3 * i];
      const double xc = s.cam.R[0] * m[0] + s.cam.R[1] * m[1] + s.cam.R[2] * m[2] + s.cam.t[0];
      if (xc > 0 || z_cam(i) < 0.3 || s.log_radii[i] > std::log(0.03)) continue;
      kept.means.insert(kept.means.end(), m, m + 3);
      kept.log_radii.push_back(s.log_radii[i]);
      kept.colors.insert(kept.colors.end(), &s.colors[3 * i], &s.colors[3 * i] + 3);
      kept.opacity_logits.push_back(s.opacity_logits[i]);
      kept.semantics.insert(kept.semantics.end(), s.semantics.begin() + size_t(D) * i,
                            s.semantics.begin() + size_t(D) * (i + 1));
    }
    s = kept;
  }
  if (extra & kHuge) {  // 1 m radius at 2 m in front of the camera: sigma of ~0.4 image widths
    const double pc[3] = {0.05 - s.cam.t[0], -0.03 - s.cam.t[1], 2.0 - s.cam.t[2]};
    for (int r = 0; r < 3; ++r)
      s.means.push_back(s.cam.R[r] * pc[0] + s.cam.R[3 + r] * pc[1] + s.cam.R[6 + r] * pc[2]);
    s.log_radii.push_back(std::log(1.0));
    s.colors.insert(s.colors.end(), {0.2, 0.7, 0.4});
    s.opacity_logits.push_back(0.3);
    for (int d = 0; d < D; ++d) s.semantics.push_back(0.1 * d);
  }
  return s;
}

bool close(float a, float b) { return std::abs(a - b) <= 1e-5f * std::max(std::abs(a), std::abs(b)) + 1e-6f; }

/// The flipped pixels (see the file comment) of two forward passes of the same scene.
std::vector<unsigned char> flipped_pixels(const Scene& s, const RenderResult& cpu,
                                          const RenderResult& dev, size_t& count) {
  const int W = s.fs.cam.width, H = s.fs.cam.height;
  std::vector<unsigned char> flip(size_t(W) * H, 0);
  const auto differs = [](const ImageF& a, const ImageF& b, size_t p) {
    for (int c = 0; c < a.channels; ++c)
      if (!close(a.data[p * a.channels + c], b.data[p * b.channels + c])) return true;
    return false;
  };
  for (size_t p = 0; p < flip.size(); ++p)
    flip[p] = blend_record(cpu).last_index.data[p] != blend_record(dev).last_index.data[p] ||
              differs(cpu.color, dev.color, p) ||
              differs(cpu.depth, dev.depth, p) || differs(cpu.silhouette, dev.silhouette, p) ||
              differs(blend_record(cpu).final_T, blend_record(dev).final_T, p) ||
              (!cpu.semantics.empty() && differs(cpu.semantics, dev.semantics, p));

  // Clamp decisions, from the CPU's own lists (the CPU pipeline run again on the same floats).
  cpu::ForwardState<float> st;
  cpu::ForwardImages<float> im;
  cpu::render_forward(s.fs.view(), s.fs.cam, true, 2, st, im);
  const int tiles_x = s.fs.cam.tiles_x(), tiles = tiles_x * s.fs.cam.tiles_y();
  for (int tile = 0; tile < tiles; ++tile) {
    const uint64_t begin = st.bins.tile_ranges[2 * tile], end = st.bins.tile_ranges[2 * tile + 1];
    const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
    for (uint64_t k = begin; k < end; ++k) {
      const uint32_t gi = st.bins.slot_owner[st.bins.slots[k]];
      const int32_t* box = &st.proj.pixel_box[4 * gi];
      for (int py = std::max(box[1], ty0); py <= std::min({box[3], ty0 + HS_TILE_SIZE - 1, H - 1}); ++py)
        for (int px = std::max(box[0], tx0); px <= std::min({box[2], tx0 + HS_TILE_SIZE - 1, W - 1}); ++px) {
          if (int64_t(k - begin) >= im.last_index.at(px, py)) continue;
          const double dx = st.proj.mean2d[2 * gi] - px, dy = st.proj.mean2d[2 * gi + 1] - py;
          const double power = 0.5 * (st.proj.conic[3 * gi] * dx * dx + st.proj.conic[3 * gi + 2] * dy * dy) +
                               st.proj.conic[3 * gi + 1] * dx * dy;
          const double a = st.proj.opacity[gi] * std::exp(-power);
          if (std::abs(a - HS_ALPHA_MAX) <= 1e-5 * HS_ALPHA_MAX) flip[size_t(py) * W + px] = 1;
        }
    }
  }
  count = 0;
  for (unsigned char f : flip) count += f;
  return flip;
}

/// Random output gradients for every channel, zero at the flipped pixels.
RenderGradInput random_grads(const Scene& s, bool semantics, const std::vector<unsigned char>& flip,
                             unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  const int W = s.fs.cam.width, H = s.fs.cam.height, D = s.fs.semantic_dims;
  RenderGradInput g;
  const auto fill = [&](ImageF& im, int channels) {
    im = ImageF(W, H, channels);
    for (size_t p = 0; p < im.pixels(); ++p)
      for (int c = 0; c < channels; ++c) im.data[p * channels + c] = flip[p] ? 0.f : u(rng);
  };
  fill(g.color, 3);
  fill(g.depth, 1);
  fill(g.silhouette, 1);
  if (semantics && D) fill(g.semantics, D);
  return g;
}

struct Compared {
  size_t values = 0, nonzero = 0, failed = 0;
  std::string first;
  double worst = 0;  // largest |difference| / (|cpu| + floor)
};

// |vk - cpu| <= 1e-4 |cpu| + floor, floor = 1e-6 of the array's largest |value|: the device
// sums in another order (and with atomics in no fixed order), so a sum that cancels to ~0 is
// compared against the size of the array's gradients instead of its own.
Compared compare(const std::vector<float>& vk, const std::vector<float>& cpu) {
  Compared c;
  if (vk.size() != cpu.size()) {
    c.failed = 1;
    c.first = "size " + std::to_string(vk.size()) + " vs " + std::to_string(cpu.size());
    return c;
  }
  double scale = 0;
  for (float v : cpu) scale = std::max(scale, double(std::abs(v)));
  const double floor = 1e-6 * scale + 1e-30;
  for (size_t i = 0; i < cpu.size(); ++i) {
    ++c.values;
    if (cpu[i] != 0.f) ++c.nonzero;
    const double d = std::abs(double(vk[i]) - double(cpu[i]));
    const double tol = 1e-4 * std::abs(double(cpu[i])) + floor;
    c.worst = std::max(c.worst, d / (1e-4 * std::abs(double(cpu[i])) + floor) * 1e-4);
    if (!(d <= tol) && !c.failed++)
      c.first = "[" + std::to_string(i) + "] vulkan " + std::to_string(vk[i]) + " cpu " + std::to_string(cpu[i]);
  }
  return c;
}

void expect_same_gradients(const MapGradients& vk, const MapGradients& cpu, int D,
                           const std::string& what, size_t min_nonzero = 20) {
  struct Field {
    const char* name;
    const std::vector<float>& a;
    const std::vector<float>& b;
  };
  const Field fields[] = {{"means", vk.means, cpu.means},
                          {"log_radii", vk.log_radii, cpu.log_radii},
                          {"colors", vk.colors, cpu.colors},
                          {"opacity_logits", vk.opacity_logits, cpu.opacity_logits},
                          {"semantics", vk.semantics, cpu.semantics}};
  for (const Field& f : fields) {
    const Compared c = compare(f.a, f.b);
    EXPECT_EQ(c.failed, 0u) << what << " " << f.name << ": " << c.failed << " of " << c.values
                            << " differ; first " << c.first;
    // The comparison must exercise the field (dense random scenes are dominated by a few
    // large opaque Gaussians in front: most others are hidden and get zero gradients).
    if (std::string(f.name) != "semantics" || D > 0)
      EXPECT_GE(c.nonzero, std::min<size_t>(c.values, min_nonzero)) << what << " " << f.name << ": too few non-zero gradients";
    if (std::string(f.name) == "opacity_logits")
      std::cout << "[ compared ] " << what << ": " << c.nonzero << " of " << c.values
                << " Gaussians with a gradient, worst |difference| " << c.worst << " of the tolerance's 1e-4\n";
  }
  double scale = 0;
  for (int k = 0; k < 6; ++k) scale = std::max(scale, std::abs(cpu.pose[k]));
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(vk.pose[k], cpu.pose[k], 1e-4 * std::abs(cpu.pose[k]) + 1e-5 * scale)
        << what << " pose[" << k << "]";
  EXPECT_GT(scale, 0.0) << what;
}

struct Case {
  unsigned seed;
  size_t n;
  int width, height, D;
  unsigned extra;
};

// Compares one scene in the given modes; returns the flipped pixel count, adds the pixels.
size_t check_scene(Rasterizer& vk, const Case& cs, std::initializer_list<Mode> modes,
                   size_t& pixels, const SemanticPixelSample& semantic_pixels = {}) {
  const Scene s(scene_with(cs.seed, cs.n, cs.width, cs.height, cs.D, cs.extra));
  const std::string what = "scene " + std::to_string(cs.seed) + " (" + std::to_string(s.map.size()) +
                           " Gaussians, " + std::to_string(cs.width) + "x" +
                           std::to_string(cs.height) + ", D " + std::to_string(cs.D) + ")";
  auto cpu = make_cpu_rasterizer();
  RasterSettings settings;
  settings.semantic_pixels = semantic_pixels;
  const RenderResult fc = cpu->forward(s.map, s.camera, settings);
  const RenderResult fv = vk.forward(s.map, s.camera, settings);
  std::cout << "[ timing   ] " << what << " forward: vulkan " << fv.stats.project_ms << " + "
            << fv.stats.sort_ms << " + " << fv.stats.blend_ms << " ms, cpu " << fc.stats.project_ms
            << " + " << fc.stats.sort_ms << " + " << fc.stats.blend_ms << " ms; "
            << fv.stats.intersections << " keys\n";
  size_t flips = 0;
  const auto flip = flipped_pixels(s, fc, fv, flips);
  pixels += flip.size();
  const RenderGradInput grad = random_grads(s, true, flip, cs.seed + 1000);
  const MapGradients gc = cpu->backward(s.map, s.camera, settings, fc, grad);
  for (Mode m : modes) {
    ScopedEnv det("HIERSLAM_VULKAN_DETERMINISTIC",
                  m == Mode::Deterministic || m == Mode::Passes ? "1" : nullptr);
    ScopedEnv cas("HIERSLAM_VULKAN_NO_FLOAT_ATOMICS", m == Mode::Cas ? "1" : nullptr);
    // Several dispatches over each tile's list (what lavapipe needs on long lists).
    ScopedEnv passes("HIERSLAM_VULKAN_PASS_KEYS", m == Mode::Passes ? "37" : nullptr);
    const MapGradients gv = vk.backward(s.map, s.camera, settings, fv, grad);
    std::cout << "[ timing   ] " << what << " " << mode_name(m) << ": vulkan blend " << gv.blend_ms
              << " ms + project " << gv.project_ms << " ms, cpu " << gc.blend_ms << " + "
              << gc.project_ms << " ms\n";
    expect_same_gradients(gv, gc, cs.D, what + " " + mode_name(m));
  }
  return flips;
}

}  // namespace

TEST(VulkanGradients, MatchCpuOnSmallScenesInEveryMode) {
  VULKAN_OR_SKIP(vk);
  const Case cases[] = {
      {1, 300, 53, 37, 5, kFine},            // sizes not multiples of 16, D = 5
      {2, 2000, 100, 75, 0, kFine},          // D = 0
      {2, 2000, 100, 75, 0, 0},              // dense: a few large opaque Gaussians in front
      {3, 400, 96, 64, 5, kLeftOnly},        // empty tiles on the right
      {4, 600, 61, 45, 5, kHuge | kFine},    // one huge Gaussian over everything
  };
  size_t flips = 0, pixels = 0;
  for (const Case& c : cases)
    flips += check_scene(*vk, c, {Mode::Atomic, Mode::Cas, Mode::Deterministic, Mode::Passes}, pixels);
  std::cout << "[ flipped  ] " << flips << " of " << pixels << " pixels\n";
  EXPECT_LT(double(flips), 1e-3 * double(pixels));
}

TEST(VulkanGradients, MatchCpuOnSampledSemanticPixelsInEveryMode) {
  // RasterSettings::semantic_pixels: the semantic gradient read at the set's pixels alone, by
  // both backends (the gradient images are random everywhere).
  VULKAN_OR_SKIP(vk);
  size_t pixels = 0;
  const size_t flips = check_scene(*vk, {1, 300, 53, 37, 5, kFine},
                                   {Mode::Atomic, Mode::Cas, Mode::Deterministic, Mode::Passes}, pixels,
                                   hierslam::testing::mixed_tile_sample(53, 37, 11));
  EXPECT_LT(double(flips), 1e-3 * double(pixels) + 1);
}

TEST(VulkanGradients, MatchCpuOn100kGaussians) {
  // The atomic mode only: lavapipe runs the deterministic blend (one workgroup barrier per key)
  // at ~0.15 ms per key of a tile list, i.e. 15 s here; it is covered on the smaller scenes.
  VULKAN_OR_SKIP(vk);
  size_t pixels = 0;
  const size_t flips = check_scene(*vk, {5, 100000, 80, 60, 2, kFine | kHuge}, {Mode::Atomic}, pixels);
  std::cout << "[ flipped  ] " << flips << " of " << pixels << " pixels\n";
  EXPECT_LT(double(flips), 1e-3 * double(pixels));
}

TEST(VulkanGradients, EmptyTilesAreEmpty) {
  // The left-only scene above leaves whole tiles without any contributor. Such a tile must
  // render nothing (black, depth 0, silhouette 0, transmittance 1) and send no gradient back:
  // with the output gradients non-zero on the empty tiles only, every map and pose gradient
  // is exactly zero.
  VULKAN_OR_SKIP(vk);
  const Scene s(scene_with(3, 400, 96, 64, 5, kLeftOnly));
  const RenderResult f = vk->forward(s.map, s.camera, RasterSettings{});
  const int W = 96, H = 64;
  std::vector<unsigned char> outside_empty_tiles(size_t(W) * H, 1);
  int empty = 0;
  for (int ty = 0; ty < H / 16; ++ty)
    for (int tx = 0; tx < W / 16; ++tx) {
      bool none = true;
      for (int y = 16 * ty; y < 16 * ty + 16; ++y)
        for (int x = 16 * tx; x < 16 * tx + 16; ++x) none = none && blend_record(f).last_index.at(x, y) == 0;
      if (!none) continue;
      ++empty;
      for (int y = 16 * ty; y < 16 * ty + 16; ++y)
        for (int x = 16 * tx; x < 16 * tx + 16; ++x) {
          outside_empty_tiles[size_t(y) * W + x] = 0;
          for (int c = 0; c < 3; ++c) ASSERT_EQ(f.color.at(x, y, c), 0.f) << x << "," << y;
          ASSERT_EQ(f.depth.at(x, y), 0.f) << x << "," << y;
          ASSERT_EQ(f.silhouette.at(x, y), 0.f) << x << "," << y;
          ASSERT_EQ(blend_record(f).final_T.at(x, y), 1.f) << x << "," << y;
        }
    }
  ASSERT_GT(empty, 0) << "the scene was meant to leave tiles empty";
  const RenderGradInput grad = random_grads(s, true, outside_empty_tiles, 5);
  const MapGradients g = vk->backward(s.map, s.camera, RasterSettings{}, f, grad);
  const auto all_zero = [](const std::vector<float>& v) {
    for (float x : v)
      if (x != 0.f) return false;
    return true;
  };
  EXPECT_TRUE(all_zero(g.means));
  EXPECT_TRUE(all_zero(g.log_radii));
  EXPECT_TRUE(all_zero(g.colors));
  EXPECT_TRUE(all_zero(g.opacity_logits));
  EXPECT_TRUE(all_zero(g.semantics));
  EXPECT_EQ(g.pose, Vec6::Zero());
}

TEST(VulkanGradients, DeterministicModeIsBitIdentical) {
  VULKAN_OR_SKIP(vk);
  const Scene s(scene_with(6, 3000, 70, 50, 5, kHuge | kFine));
  RasterSettings settings;
  const RenderResult f = vk->forward(s.map, s.camera, settings);
  const std::vector<unsigned char> none(size_t(70) * 50, 0);
  const RenderGradInput grad = random_grads(s, true, none, 77);
  settings.deterministic = true;  // the settings field, as the environment variable above
  const MapGradients a = vk->backward(s.map, s.camera, settings, f, grad);
  const RenderResult f2 = vk->forward(s.map, s.camera, settings);
  const MapGradients b = vk->backward(s.map, s.camera, settings, f2, grad);
  EXPECT_EQ(a.means, b.means);
  EXPECT_EQ(a.log_radii, b.log_radii);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.opacity_logits, b.opacity_logits);
  EXPECT_EQ(a.semantics, b.semantics);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(a.pose[k], b.pose[k]);
}

TEST(VulkanGradients, UnrenderedSemanticsHaveNoGradient) {
  // As the CPU backend: without rendered semantic channels the semantic gradient is empty.
  VULKAN_OR_SKIP(vk);
  const Scene s(scene_with(8, 500, 40, 30, 4, kFine));
  auto cpu = make_cpu_rasterizer();
  RasterSettings settings;
  settings.render_semantics = false;
  const RenderResult fc = cpu->forward(s.map, s.camera, settings);
  const RenderResult fv = vk->forward(s.map, s.camera, settings);
  size_t flips = 0;
  const auto flip = flipped_pixels(s, fc, fv, flips);
  const RenderGradInput grad = random_grads(s, false, flip, 3);
  const MapGradients gc = cpu->backward(s.map, s.camera, settings, fc, grad);
  const MapGradients gv = vk->backward(s.map, s.camera, settings, fv, grad);
  EXPECT_TRUE(gv.semantics.empty());
  expect_same_gradients(gv, gc, 0, "unrendered semantics");
}

TEST(VulkanGradients, PoseJacobianMatchesCpu) {
  VULKAN_OR_SKIP(vk);
  const Scene s(scene_with(7, 1500, 67, 41, 3, kHuge | kFine));
  auto cpu = make_cpu_rasterizer();
  RasterSettings settings;
  settings.render_semantics = false;
  const RenderResult fc = cpu->forward(s.map, s.camera, settings);
  const RenderResult fv = vk->forward(s.map, s.camera, settings);
  size_t flips = 0;
  const auto flip = flipped_pixels(s, fc, fv, flips);
  EXPECT_LT(double(flips), 1e-3 * double(flip.size()) + 1);
  for (int stride : {1, 3}) {
    const PoseJacobian jc = cpu->pose_jacobian(s.map, s.camera, settings, fc, stride);
    const PoseJacobian jv = vk->pose_jacobian(s.map, s.camera, settings, fv, stride);
    ASSERT_EQ(jv.image.data.size(), jc.image.data.size());
    EXPECT_EQ(jv.stride, stride);
    double scale = 0;
    for (float v : jc.image.data) scale = std::max(scale, double(std::abs(v)));
    size_t bad = 0, compared = 0, nonzero = 0;
    for (size_t p = 0; p < flip.size(); ++p) {
      if (flip[p]) continue;
      for (int k = 0; k < PoseJacobian::kWidth; ++k) {
        const float a = jv.image.data[p * PoseJacobian::kWidth + k];
        const float b = jc.image.data[p * PoseJacobian::kWidth + k];
        ++compared;
        nonzero += b != 0.f;
        if (std::abs(a - b) > 1e-4 * std::abs(b) + 1e-6 * scale) ++bad;
      }
    }
    EXPECT_EQ(bad, 0u) << "stride " << stride << ": " << bad << " of " << compared;
    EXPECT_GT(nonzero, compared / (4 * stride * stride));
  }

  // The interface's identity on the device alone: sum over pixels of g . J is the backward
  // pass's pose gradient for output gradients g.
  const PoseJacobian jv = vk->pose_jacobian(s.map, s.camera, settings, fv, 1);
  const RenderGradInput grad = random_grads(s, false, std::vector<unsigned char>(flip.size(), 0), 11);
  const MapGradients gv = vk->backward(s.map, s.camera, settings, fv, grad);
  double sum[6] = {0, 0, 0, 0, 0, 0}, scale = 0;
  for (size_t p = 0; p < flip.size(); ++p) {
    const float* J = &jv.image.data[p * PoseJacobian::kWidth];
    const float g[5] = {grad.color.data[3 * p], grad.color.data[3 * p + 1], grad.color.data[3 * p + 2],
                        grad.depth.data[p], grad.silhouette.data[p]};
    for (int c = 0; c < 5; ++c)
      for (int k = 0; k < 6; ++k) sum[k] += double(g[c]) * J[6 * c + k];
  }
  for (int k = 0; k < 6; ++k) scale = std::max(scale, std::abs(sum[k]));
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(gv.pose[k], sum[k], 1e-4 * scale) << "pose[" << k << "]";
}

TEST(VulkanGradients, LongTileListsAreWalkedToTheEnd) {
  // 12000 Gaussians over one tile that every pixel skips (alpha < 1/255) in front of one opaque
  // Gaussian: every pixel's list is 12001 keys long. Lavapipe silently ends a shader's loops
  // after 65535 iterations in all; the backward blend must still reach the opaque Gaussian (on
  // lavapipe it splits lists into windows of 5000 to 7500 keys here, one dispatch each).
  VULKAN_OR_SKIP(vk);
  GaussianMap map(0);
  const float color[3] = {0.1f, 0.2f, 0.3f}, red[3] = {1.f, 0.f, 0.f};
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.02f, 0.02f);
  for (int i = 0; i < 12000; ++i) {
    const float mean[3] = {u(rng), u(rng), 1.f + 0.5f * float(i) / 12000.f};
    map.add(mean, std::log(0.05f), color, std::log(0.003f / 0.997f));  // opacity 0.003
  }
  const float back[3] = {0.1f, -0.05f, 3.f};
  map.add(back, std::log(0.5f), red, 0.5f);
  Camera cam;
  cam.intrinsics = {40, 40, 7.5, 7.5, 16, 16};
  RasterSettings settings;
  auto cpu = make_cpu_rasterizer();
  const RenderResult fc = cpu->forward(map, cam, settings);
  const RenderResult fv = vk->forward(map, cam, settings);
  ASSERT_EQ(blend_record(fc).last_index.at(7, 7), 12001);
  if (blend_record(fv).last_index.at(7, 7) != 12001)
    GTEST_SKIP() << "the forward pass does not reach the end of the list on this device";
  RenderGradInput grad;
  grad.color = ImageF(16, 16, 3, 0.5f);
  grad.depth = ImageF(16, 16, 1, -0.25f);
  grad.silhouette = ImageF(16, 16, 1, 0.125f);
  const MapGradients gc = cpu->backward(map, cam, settings, fc, grad);
  ASSERT_NE(gc.opacity_logits.back(), 0.f);
  for (bool deterministic : {false, true}) {
    settings.deterministic = deterministic;
    const MapGradients gv = vk->backward(map, cam, settings, fv, grad);
    // Only the opaque Gaussian has a gradient (the others are all skipped).
    expect_same_gradients(gv, gc, 0, deterministic ? "long list deterministic" : "long list atomic", 1);
    EXPECT_NEAR(gv.opacity_logits.back(), gc.opacity_logits.back(), 1e-4 * std::abs(gc.opacity_logits.back()));
  }
}

TEST(VulkanGradients, EmptyMapAndNothingVisible) {
  VULKAN_OR_SKIP(vk);
  Camera cam;
  cam.intrinsics = {100, 100, 31.5, 23.5, 64, 48};
  RenderGradInput grad;
  grad.color = ImageF(64, 48, 3, 1.f);
  grad.depth = ImageF(64, 48, 1, 1.f);
  for (bool deterministic : {false, true}) {
    RasterSettings settings;
    settings.deterministic = deterministic;
    GaussianMap empty(3);
    const RenderResult e = vk->forward(empty, cam, settings);
    const MapGradients ge = vk->backward(empty, cam, settings, e, grad);
    EXPECT_TRUE(ge.means.empty());
    EXPECT_EQ(ge.pose, Vec6::Zero());
    const PoseJacobian je = vk->pose_jacobian(empty, cam, settings, e, 2);
    EXPECT_EQ(je.image.data, std::vector<float>(size_t(64) * 48 * PoseJacobian::kWidth, 0.f));

    GaussianMap behind(3);  // everything behind the camera: culled
    const float m[3] = {0.f, 0.f, -1.f}, c[3] = {1.f, 1.f, 1.f}, h[3] = {1.f, 2.f, 3.f};
    for (int i = 0; i < 5; ++i) behind.add(m, -2.f, c, 2.f, h);
    const RenderResult b = vk->forward(behind, cam, settings);
    const MapGradients gb = vk->backward(behind, cam, settings, b, grad);
    EXPECT_EQ(gb.means, std::vector<float>(15, 0.f));
    EXPECT_EQ(gb.opacity_logits, std::vector<float>(5, 0.f));
    EXPECT_EQ(gb.semantics, std::vector<float>(15, 0.f));
    EXPECT_EQ(gb.pose, Vec6::Zero());

    RenderGradInput wrong;
    wrong.color = ImageF(32, 48, 3, 1.f);
    EXPECT_THROW(vk->backward(behind, cam, settings, b, wrong), Error);
  }
}
