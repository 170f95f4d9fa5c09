// The mapping loss on the device (shaders/mapping_loss_*.comp, train/vulkan/mapping_loss.h)
// against the CPU losses of src/losses, combined as src/slam/mapping/optimize_map.cpp does:
// the loss value to 1e-5 relative, grad_color and grad_depth to 1e-4 relative with an
// absolute floor of 1e-6 x the largest |gradient|. Random renders and observations (colours in
// [0, 1], depths 0.5 to 4 m, observed depths 0, NaN and inf here and there, some values equal
// so that the L1 sign is 0) at sizes that are not multiples of the 16 x 16 tile, smaller than
// the 11-tap window, and one large; SSIM weight 0.2 and 0; every depth invalid; two slots in
// one batch. Skips when there is no Vulkan device.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/losses.h>

#include "losses/gaussian_window.h"
#include "train/vulkan/mapping_loss.h"
#include "raster/device_tolerance.h"
#include "raster/vulkan_test_device.h"

namespace hierslam {
namespace {

struct View {
  ImageF color, depth;                    // the render
  ImageF observed_color, observed_depth;  // the view
  uint32_t valid = 0;                     // observed depth > 0 and finite
};

View random_view(int w, int h, unsigned seed, bool all_invalid = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.f, 1.f), metres(0.5f, 4.f);
  View v{ImageF(w, h, 3), ImageF(w, h, 1), ImageF(w, h, 3), ImageF(w, h, 1)};
  for (size_t i = 0; i < v.color.data.size(); ++i) {
    v.color.data[i] = unit(rng);
    // 2 % equal values: the L1 gradient's sign is 0 there.
    v.observed_color.data[i] = unit(rng) < 0.02f ? v.color.data[i] : unit(rng);
  }
  for (size_t p = 0; p < v.depth.data.size(); ++p) {
    v.depth.data[p] = metres(rng);
    const float u = unit(rng);
    float o = metres(rng);
    if (all_invalid || u < 0.08f) o = 0.f;
    else if (u < 0.12f) o = std::numeric_limits<float>::quiet_NaN();
    else if (u < 0.13f) o = std::numeric_limits<float>::infinity();
    else if (u < 0.14f) o = -1.f;
    else if (u < 0.15f) o = v.depth.data[p];
    v.observed_depth.data[p] = o;
    if (std::isfinite(o) && o > 0) ++v.valid;
  }
  return v;
}

// The CPU mapping loss of the host map optimizer: depth L1 and mapping_color_loss, weighted.
double cpu_loss(const View& v, const MappingLossWeights& w, ImageF& grad_color, ImageF& grad_depth) {
  const double depth_loss = depth_l1_loss(v.depth, v.observed_depth, Reduction::kMean, {}, &grad_depth);
  const double color_loss = mapping_color_loss(v.color, v.observed_color, {}, &grad_color, w.ssim);
  for (float& g : grad_depth.data) g *= float(w.depth);
  for (float& g : grad_color.data) g *= float(w.color);
  return double(w.depth) * depth_loss + double(w.color) * color_loss;
}

// The device side: input buffers, outputs, one MappingLoss.
struct Device {
  explicit Device(std::shared_ptr<vk::Context> ctx)
      : ctx(ctx), loss(ctx), color(ctx, "color"), depth(ctx, "depth"), observed_color(ctx, "observed color"),
        observed_depth(ctx, "observed depth"), grad_color(ctx, "grad color"), grad_depth(ctx, "grad depth"),
        values(ctx, "loss values") {}

  void upload(const View& v) {
    put(color, v.color);
    put(depth, v.depth);
    put(observed_color, v.observed_color);
    put(observed_depth, v.observed_depth);
  }
  static void put(vk::Buffer& b, const ImageF& im) {
    b.ensure(im.data.size() * sizeof(float));
    if (!im.data.empty()) b.upload(im.data.data(), im.data.size() * sizeof(float));
  }
  static std::vector<float> get(const vk::Buffer& b, size_t n) {
    std::vector<float> out(n);
    if (n) b.download(out.data(), n * sizeof(float));
    return out;
  }
  void record(vk::Batch& batch, const View& v, const MappingLossWeights& w, uint32_t slot) {
    loss.record(batch, color, depth, observed_color, observed_depth, v.color.width, v.color.height, v.valid, w,
                grad_color, grad_depth, values, slot);
  }

  std::shared_ptr<vk::Context> ctx;
  vk::MappingLoss loss;
  vk::Buffer color, depth, observed_color, observed_depth, grad_color, grad_depth, values;
};

double expect_close(const std::vector<float>& dev, const std::vector<float>& cpu, const std::string& what) {
  return testing::expect_within_tolerance(dev, cpu, what);
}

// Runs one view through both (the device writing slot 1 of 4) and compares; prints the errors.
void compare(Device& d, const View& v, const MappingLossWeights& w, const std::string& what) {
  SCOPED_TRACE(what);
  ImageF gc, gd;
  const double cpu = cpu_loss(v, w, gc, gd);
  d.upload(v);
  d.values.ensure(4 * sizeof(float));
  const float sentinel[4] = {-7.f, -7.f, -7.f, -7.f};
  d.values.upload(sentinel, sizeof sentinel);
  vk::Batch batch(d.ctx);
  d.record(batch, v, w, 1);
  batch.submit_and_wait();
  const std::vector<float> values = Device::get(d.values, 4);
  EXPECT_EQ(values[0], -7.f);
  EXPECT_EQ(values[2], -7.f);
  EXPECT_EQ(values[3], -7.f);
  const double rel = std::abs(double(values[1]) - cpu) / std::max(std::abs(cpu), 1e-30);
  EXPECT_LE(rel, 1e-5) << "loss: device " << values[1] << " cpu " << cpu;
  const size_t n = v.depth.data.size();
  const double rc = expect_close(Device::get(d.grad_color, 3 * n), gc.data, "grad_color");
  const double rd = expect_close(Device::get(d.grad_depth, n), gd.data, "grad_depth");
  std::printf("%-28s loss %.8g (cpu %.8g, rel %.2g); worst error / tolerance: colour %.3g, depth %.3g\n",
              what.c_str(), values[1], cpu, rel, rc, rd);
}

std::string name(int w, int h, float s) {
  return std::to_string(w) + "x" + std::to_string(h) + " ssim " + std::to_string(s).substr(0, 3);
}

TEST(VulkanMappingLoss, WindowIsTheCpuWindow) {
  HS_REQUIRE_VULKAN(ctx);
  vk::MappingLoss loss(ctx);
  const auto& cpu = losses_detail::ssim_window();
  for (int i = 0; i < 11; ++i) EXPECT_EQ(loss.window()[i], float(cpu[i])) << i;
}

TEST(VulkanMappingLoss, MatchesTheCpuLossAtAnySize) {
  HS_REQUIRE_VULKAN(ctx);
  Device d(ctx);
  // Not multiples of 16, smaller than the 11-tap window, single rows and columns, one tile.
  const int sizes[][2] = {{64, 48}, {37, 29}, {7, 5}, {1, 1}, {17, 1}, {1, 23}, {16, 16}, {300, 170}};
  unsigned seed = 1;
  for (const auto& sz : sizes)
    for (float s : {0.2f, 0.f}) {
      MappingLossWeights w;
      w.ssim = s;
      compare(d, random_view(sz[0], sz[1], seed++), w, name(sz[0], sz[1], s));
    }
  // Other weights (the colour term alone, SSIM alone).
  compare(d, random_view(45, 31, 99), {0.f, 1.f, 0.5f}, "45x31 colour only, ssim 0.5");
  compare(d, random_view(45, 31, 98), {2.f, 1.f, 1.f}, "45x31 ssim 1");
}

TEST(VulkanMappingLoss, MatchesTheCpuLossAtReplicaSize) {
  HS_REQUIRE_VULKAN(ctx);
  Device d(ctx);
  const View v = random_view(1200, 680, 7);
  compare(d, v, {}, "1200x680 ssim 0.2");
  // The time of record() + submit (the buffers already sized), median of 3: informative.
  std::vector<double> ms;
  vk::Batch batch(ctx);
  for (int i = 0; i < 3; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    d.record(batch, v, {}, 0);
    batch.submit_and_wait();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::printf("1200x680 record + submit: median %.1f ms (min %.1f, max %.1f) on %s\n", ms[1], ms[0], ms[2],
              ctx->info().name.c_str());
}

TEST(VulkanMappingLoss, NoValidDepthGivesNoDepthTerm) {
  HS_REQUIRE_VULKAN(ctx);
  Device d(ctx);
  const View v = random_view(37, 29, 11, true);
  ASSERT_EQ(v.valid, 0u);
  compare(d, v, {}, "37x29 all depth invalid");
  const std::vector<float> gd = Device::get(d.grad_depth, v.depth.data.size());
  for (float g : gd) ASSERT_EQ(g, 0.f);
}

TEST(VulkanMappingLoss, TwoSlotsInOneBatchKeepEachOthersValues) {
  HS_REQUIRE_VULKAN(ctx);
  Device a(ctx), b(ctx);
  vk::MappingLoss shared_loss(ctx);  // one object for both calls: its scratch is reused in order
  const View va = random_view(64, 48, 21), vb = random_view(37, 29, 22);
  ImageF gca, gda, gcb, gdb;
  const MappingLossWeights w;
  const double la = cpu_loss(va, w, gca, gda), lb = cpu_loss(vb, w, gcb, gdb);
  a.upload(va);
  b.upload(vb);
  vk::Buffer values(ctx, "loss values");
  values.ensure(3 * sizeof(float));
  const float init[3] = {-1.f, 42.f, -1.f};
  values.upload(init, sizeof init);
  vk::Batch batch(ctx);
  // The larger image first, then the smaller one over the same scratch buffers.
  shared_loss.record(batch, a.color, a.depth, a.observed_color, a.observed_depth, 64, 48, va.valid, w, a.grad_color,
                     a.grad_depth, values, 2);
  shared_loss.record(batch, b.color, b.depth, b.observed_color, b.observed_depth, 37, 29, vb.valid, w, b.grad_color,
                     b.grad_depth, values, 0);
  batch.submit_and_wait();
  const std::vector<float> got = Device::get(values, 3);
  EXPECT_NEAR(got[2], la, 1e-5 * la);
  EXPECT_NEAR(got[0], lb, 1e-5 * lb);
  EXPECT_EQ(got[1], 42.f);
  expect_close(Device::get(a.grad_color, gca.data.size()), gca.data, "grad_color of slot 2");
  expect_close(Device::get(a.grad_depth, gda.data.size()), gda.data, "grad_depth of slot 2");
  expect_close(Device::get(b.grad_color, gcb.data.size()), gcb.data, "grad_color of slot 0");
  expect_close(Device::get(b.grad_depth, gdb.data.size()), gdb.data, "grad_depth of slot 0");
}

TEST(VulkanMappingLoss, EmptyImageAndBadBuffers) {
  HS_REQUIRE_VULKAN(ctx);
  Device d(ctx);
  const View v = random_view(20, 10, 5);
  d.upload(v);
  d.values.ensure(sizeof(float));
  const float one = 3.f;
  d.values.upload(&one, sizeof one);
  {
    vk::Batch batch(ctx);  // an empty image: L = 0, as the CPU losses (nothing to compare)
    d.loss.record(batch, d.color, d.depth, d.observed_color, d.observed_depth, 0, 0, 0, {}, d.grad_color,
                  d.grad_depth, d.values, 0);
    batch.submit_and_wait();
    EXPECT_EQ(Device::get(d.values, 1)[0], 0.f);
  }
  vk::Batch batch(ctx);
  const size_t slots = d.values.size() / sizeof(float);
  // loss_values without slot + 1 floats; an input smaller than its image; a negative size.
  EXPECT_THROW(d.loss.record(batch, d.color, d.depth, d.observed_color, d.observed_depth, 20, 10, v.valid, {},
                             d.grad_color, d.grad_depth, d.values, uint32_t(slots)),
               Error);
  EXPECT_THROW(d.loss.record(batch, d.color, d.depth, d.observed_color, d.observed_depth, 2000, 1000, v.valid, {},
                             d.grad_color, d.grad_depth, d.values, 0),
               Error);
  EXPECT_THROW(d.loss.record(batch, d.color, d.depth, d.observed_color, d.observed_depth, -1, 10, v.valid, {},
                             d.grad_color, d.grad_depth, d.values, 0),
               Error);
}

}  // namespace
}  // namespace hierslam
