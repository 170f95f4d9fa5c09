// The host layer of the Vulkan backend (context, buffer, kernel, batch) on a trivial stage:
// the multi-level exclusive scan, against std::exclusive_scan.
#include <gtest/gtest.h>

#include <numeric>
#include <random>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

#include "raster/vulkan/batch.h"
#include "raster/vulkan/push_constants.h"
#include "raster/vulkan/scan.h"
#include "vulkan_test_device.h"

namespace hierslam {
namespace {

TEST(VulkanHost, ContextReportsTheDevice) {
  HS_REQUIRE_VULKAN(ctx);
  const vk::DeviceInfo& info = ctx->info();
  EXPECT_FALSE(info.name.empty());
  EXPECT_GE(info.max_workgroup_invocations, 256u);
  EXPECT_GE(info.max_shared_memory, 16384u);
  EXPECT_GT(info.subgroup_size, 0u);
  std::printf("device: %s (%s), subgroup %u, float atomic add %d, host-visible device memory %d\n",
              info.name.c_str(), info.type.c_str(), info.subgroup_size, int(info.float_atomic_add),
              int(info.host_visible_device_memory));
}

TEST(VulkanHost, UnknownDeviceNameListsTheDevices) {
  HS_REQUIRE_VULKAN(ctx);
  try {
    vk::Context::create("no-such-device-xyz");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no-such-device-xyz"), std::string::npos) << what;
    EXPECT_NE(what.find(ctx->info().name), std::string::npos) << what;
  }
  EXPECT_THROW(vk::Context::create("99"), Error);
}

TEST(VulkanHost, BufferGrowsByDoublingAndRoundTrips) {
  HS_REQUIRE_VULKAN(ctx);
  vk::Buffer b(ctx, "test");
  b.ensure(1000);
  EXPECT_GE(b.size(), 1000u);
  const size_t first = b.size();
  b.ensure(first + 4);
  EXPECT_GE(b.size(), 2 * first);
  std::vector<uint32_t> data(300);
  std::iota(data.begin(), data.end(), 7u);
  b.upload(data.data(), 4 * data.size(), 40);
  std::vector<uint32_t> back(300);
  b.download(back.data(), 4 * back.size(), 40);
  EXPECT_EQ(back, data);
  // ensure_keep keeps the prefix
  b.ensure_keep(16 * b.size(), 4 * 310);
  std::fill(back.begin(), back.end(), 0u);
  b.download(back.data(), 4 * back.size(), 40);
  EXPECT_EQ(back, data);
  EXPECT_THROW(b.upload(data.data(), 4 * data.size(), b.size() - 4), Error);
}

TEST(VulkanHost, OutOfMemoryNamesTheBuffer) {
  HS_REQUIRE_VULKAN(ctx);
  vk::Buffer b(ctx, "huge_test_buffer");
  try {
    b.ensure(size_t(1) << 50);  // 1 PiB
    FAIL() << "expected an out-of-memory error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("huge_test_buffer"), std::string::npos) << e.what();
    std::printf("%s\n", e.what());
  }
  b.ensure(1024);  // still usable afterwards
  EXPECT_GE(b.size(), 1024u);
}

TEST(VulkanHost, FillAndCopy) {
  HS_REQUIRE_VULKAN(ctx);
  vk::Buffer a(ctx, "a"), b(ctx, "b");
  a.ensure(4096);
  b.ensure(4096);
  vk::Batch batch(ctx);
  batch.fill(a, 0xdeadbeefu, 4096);
  batch.copy(a, b, 2048, 0, 1024);
  batch.submit_and_wait();
  std::vector<uint32_t> out(1024);
  b.download(out.data(), 4096);
  for (int i = 256; i < 768; ++i) ASSERT_EQ(out[i], 0xdeadbeefu) << i;
}

TEST(VulkanHost, ScanMatchesStdExclusiveScanForAnyCount) {
  HS_REQUIRE_VULKAN(ctx);
  vk::ScanStage scan(ctx);
  vk::Batch batch(ctx);
  vk::Buffer in(ctx, "in"), out(ctx, "out");
  std::mt19937 rng(5);
  for (uint32_t n : {0u, 1u, 2u, 1023u, 1024u, 1025u, 4097u, 1048576u + 3u, 1500000u}) {
    std::vector<uint32_t> v(n);
    for (auto& x : v) x = rng() % 50;
    std::vector<uint32_t> want(n + 1);
    std::exclusive_scan(v.begin(), v.end(), want.begin(), 0u);
    want[n] = std::accumulate(v.begin(), v.end(), 0u);
    in.ensure(4 * n);
    out.ensure(4 * (n + 1));
    in.upload(v.data(), 4 * n);
    scan.record(batch, in, out, n, n + 1);
    batch.submit_and_wait();
    std::vector<uint32_t> got(n + 1);
    out.download(got.data(), 4 * (n + 1));
    size_t bad = 0;
    while (bad < got.size() && got[bad] == want[bad]) ++bad;
    ASSERT_EQ(bad, got.size()) << "n = " << n << " first mismatch at " << bad << ": " << got[bad] << " vs " << want[bad];
  }
  // In place.
  std::vector<uint32_t> v(5000, 3u), want(5000);
  std::exclusive_scan(v.begin(), v.end(), want.begin(), 0u);
  in.upload(v.data(), 4 * v.size());
  scan.record(batch, in, in, 5000, 5000);
  batch.submit_and_wait();
  std::vector<uint32_t> got(5000);
  in.download(got.data(), 4 * got.size());
  EXPECT_EQ(got, want);
}

TEST(VulkanHost, RasterizerFactory) {
  std::string note;
  auto cpu = make_rasterizer("cpu", &note);
  EXPECT_EQ(cpu->name(), "cpu");
  EXPECT_TRUE(note.empty());
  auto any = make_rasterizer("auto", &note);
  std::string why, resolved_note;
  // resolve_backend names what "auto" makes, without building it.
  const std::string resolved = resolve_backend("auto", &resolved_note);
  EXPECT_EQ(resolved, any->name());
  EXPECT_EQ(resolved_note, note);
  EXPECT_EQ(resolve_backend("cpu"), "cpu");
  EXPECT_EQ(resolve_backend("vulkan:1"), "vulkan:1");
  if (auto ctx = testing::vulkan_context(&why)) {
    EXPECT_EQ(any->name(), "vulkan");
    EXPECT_TRUE(note.empty()) << note;
    // A device by index and by (part of) its name.
    EXPECT_EQ(make_rasterizer("vulkan:" + std::to_string(ctx->info().index))->name(), "vulkan");
    EXPECT_EQ(make_rasterizer("vulkan:" + ctx->info().name.substr(0, 4))->name(), "vulkan");
    EXPECT_THROW(make_rasterizer("vulkan:no-such-device"), Error);
  } else {
    EXPECT_EQ(any->name(), "cpu");
    EXPECT_NE(note.find("CPU"), std::string::npos) << note;
  }
  EXPECT_THROW(make_rasterizer("metal", &note), Error);
}


namespace {

// A push struct laid out unlike project_gaussians' block: count first, then the camera.
struct SwappedProjectPush {
  uint32_t count = 0;
  vk::CameraBlock camera;
  static auto members() { return std::make_tuple(&SwappedProjectPush::count, &SwappedProjectPush::camera); }
};
// adam's push struct without its last member.
struct ShortAdamPush {
  uint32_t count;
  float b1, b2, eps, step;
  static auto members() {
    return std::make_tuple(&ShortAdamPush::count, &ShortAdamPush::b1, &ShortAdamPush::b2, &ShortAdamPush::eps,
                           &ShortAdamPush::step);
  }
};

template <typename Push>
void expect_matches(const std::shared_ptr<vk::Context>& ctx, const std::string& kernel) {
  vk::Kernel k(ctx, kernel);
  EXPECT_FALSE(k.push_block().empty()) << kernel;
  EXPECT_NO_THROW(k.check_push(vk::push_layout<Push>())) << kernel;
}

}  // namespace

// Every host push struct (push_constants.h) against the push block its shaders declare, read
// from the SPIR-V: member count, each member's offset and size. The camera block is one
// 96-byte member (mat4, vec4, uvec2, two floats).
TEST(VulkanHost, PushConstantsMatchTheShadersPushBlocks) {
  HS_REQUIRE_VULKAN(ctx);
  using namespace vk;
  expect_matches<ProjectPush>(ctx, "project_gaussians");
  expect_matches<EmitKeysPush>(ctx, "emit_keys");
  expect_matches<TileRangesPush>(ctx, "tile_ranges");
  expect_matches<BlendForwardPush>(ctx, "blend_forward");
  expect_matches<RadixSortPush>(ctx, "radix_sort_histogram");
  expect_matches<RadixSortPush>(ctx, "radix_sort_scatter");
  expect_matches<ScanBlocksPush>(ctx, "scan_blocks");
  expect_matches<ScanAddPush>(ctx, "scan_add");
  for (const char* blend : {"blend_backward", "blend_backward_cas", "blend_backward_records"})
    expect_matches<BlendBackwardPush>(ctx, blend);
  expect_matches<ProjectBackwardPush>(ctx, "project_backward");
  expect_matches<PoseReducePush>(ctx, "pose_reduce");
  expect_matches<PoseTangentsPush>(ctx, "pose_tangents");
  expect_matches<PoseJacobianPush>(ctx, "pose_jacobian");
  expect_matches<AdamPush>(ctx, "adam");
  expect_matches<PruneFlagsPush>(ctx, "prune_flags");
  expect_matches<CompactPush>(ctx, "compact");
  expect_matches<TrackingLossPush>(ctx, "tracking_loss");
  expect_matches<MappingLossForwardPush>(ctx, "mapping_loss_forward");
  expect_matches<MappingLossBackwardPush>(ctx, "mapping_loss_backward");
  expect_matches<LossReducePush>(ctx, "mapping_loss_reduce");
  expect_matches<SemanticPreparePush>(ctx, "semantic_loss_prepare");
  expect_matches<SemanticInterPush>(ctx, "semantic_loss_inter");
  expect_matches<SemanticCrossWidePush>(ctx, "semantic_loss_cross_wide");
  expect_matches<SemanticHeadWidePush>(ctx, "semantic_loss_head_wide");
  expect_matches<SemanticHeadReducePush>(ctx, "semantic_loss_head_reduce");
  expect_matches<SemanticValuesPush>(ctx, "semantic_loss_values");
  for (int d = 16; d <= 128; d += 16) {
    expect_matches<SemanticCrossPush>(ctx, "semantic_loss_cross_d" + std::to_string(d));
    expect_matches<SemanticHeadPush>(ctx, "semantic_loss_head_d" + std::to_string(d));
  }
  const Kernel project(ctx, "project_gaussians");
  ASSERT_EQ(project.push_block().size(), 2u);
  EXPECT_EQ(project.push_block()[0], (PushMember{0, 96}));
  EXPECT_EQ(project.push_block()[1], (PushMember{96, 4}));
}

TEST(VulkanHost, PushConstantsThatDriftFromTheShaderAreRefused) {
  HS_REQUIRE_VULKAN(ctx);
  const auto refused = [&](const std::string& kernel, const vk::PushLayout& layout, const std::string& words) {
    vk::Kernel k(ctx, kernel);
    try {
      k.check_push(layout);
      ADD_FAILURE() << kernel << ": " << layout.name << " accepted";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("kernel '" + kernel + "'"), std::string::npos) << msg;
      EXPECT_NE(msg.find(layout.name), std::string::npos) << msg;
      EXPECT_NE(msg.find(words), std::string::npos) << msg;
    }
  };
  refused("project_gaussians", vk::push_layout<SwappedProjectPush>(),
          "member 0 at offset 0, 4 bytes on the host, offset 0, 96 bytes in the shader");
  refused("adam", vk::push_layout<ShortAdamPush>(), "5 members on the host, 6 in the shader");
  EXPECT_EQ(vk::push_layout<ShortAdamPush>().name, "ShortAdamPush");
}

// Buffers are bound by the names the shaders give their arrays, read from the SPIR-V: a list
// in the shader's order passes, a swapped or a short one is refused naming both sides.
TEST(VulkanHost, BindingsAreCheckedByName) {
  HS_REQUIRE_VULKAN(ctx);
  vk::Kernel adam(ctx, "adam");
  EXPECT_EQ(adam.binding_names(), (std::vector<std::string>{"params", "grads", "m", "v"}));
  vk::Kernel blend(ctx, "blend_forward");
  ASSERT_EQ(blend.binding_names().size(), 17u);
  EXPECT_EQ(blend.binding_names()[13], "final_T");
  EXPECT_EQ(blend.binding_names()[16], "pixel_box");

  vk::Buffer params(ctx, "params buffer"), grads(ctx, "grads buffer"), m(ctx, "m buffer"), v(ctx, "v buffer");
  const vk::Binding in_order[] = {{"params", &params}, {"grads", &grads}, {"m", &m}, {"v", &v}};
  EXPECT_NO_THROW(adam.check_bindings(in_order, 4));
  const vk::Binding swapped[] = {{"params", &params}, {"m", &m}, {"grads", &grads}, {"v", &v}};
  try {
    adam.check_bindings(swapped, 4);
    ADD_FAILURE() << "swapped bindings accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("kernel 'adam': binding 1 is 'grads' in the shader, the host binds 'm' (buffer 'm buffer')"),
              std::string::npos) << msg;
  }
  EXPECT_THROW(adam.check_bindings(in_order, 3), Error);
}

}  // namespace
}  // namespace hierslam
