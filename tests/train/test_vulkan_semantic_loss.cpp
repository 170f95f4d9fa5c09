// The hierarchical semantic loss on the device (shaders/semantic_loss*.comp,
// train/vulkan/semantic_loss.h) against hierslam::semantic_loss() (src/semantics, float
// per-pixel maths, double sums; the reference): the values (mean L_inter, mean L_cross) to 1e-5
// relative, grad_semantics and F's gradient (dL/dW, dL/db) to 1e-4 relative with an absolute
// floor of 1e-6 x the field's largest |value|. The trees of data/trees/replica.json (D = 27,
// K = 102) and scannet.json (D = 57, K = 550), a small hand-made tree (D = 4), flat trees (one
// level, D = K = 128: the widest register kernels; D = K = 550: the wide kernels), F with its
// seeded random initialisation, normal embeddings, labels over the tree's classes (void
// included: SemanticLossOptions counts it by default) and some unknown ids (ignored); cross
// weight 0 and 5; sizes that are not multiples of the sub-blocks; nothing counted; two calls
// in one batch; F's gradient over several accumulating dispatches; repeated runs bitwise
// identical; table and buffer errors. Skips when there is no Vulkan device.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include "train/vulkan/semantic_loss.h"
#include "semantics/small_trees.h"
#include "raster/device_tolerance.h"
#include "raster/vulkan_test_device.h"

namespace hierslam {
namespace {

std::string tree_file(const std::string& name) {
  return std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/" + name + ".json";
}

const ClassTree& replica_tree() {
  static const ClassTree t = ClassTree::load(tree_file("replica"));
  return t;
}
const ClassTree& scannet_tree() {
  static const ClassTree t = ClassTree::load(tree_file("scannet"));
  return t;
}


struct Input {
  ImageF semantics;
  ImageI32 labels;
  std::vector<int32_t> targets;  // class index, -1 = not counted
  uint32_t counted = 0;
};

// Normal embeddings; labels uniform over the tree's classes (void, id 0, among them) with 6 %
// unknown ids (-1, an unlisted id, a negative one) that both sides ignore.
Input random_input(const ClassTree& tree, int w, int h, unsigned seed, bool none_counted = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.f, 1.f);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  Input in{ImageF(w, h, tree.dims()), ImageI32(w, h, 1), {}, 0};
  for (float& v : in.semantics.data) v = normal(rng);
  const int unknown[3] = {-1, 99999, -7};
  for (int& l : in.labels.data) {
    if (none_counted || unit(rng) < 0.06f)
      l = unknown[rng() % 3];
    else
      l = tree.classes()[rng() % tree.num_classes()].id;
  }
  // As semantic_loss_impl with the default options (ignore_void = false, no mask).
  in.targets.resize(in.labels.data.size());
  for (size_t p = 0; p < in.targets.size(); ++p) {
    in.targets[p] = tree.class_index(in.labels.data[p]);
    in.counted += in.targets[p] >= 0;
  }
  return in;
}

struct Reference {
  SemanticLossValue value;
  ImageF grad;
  LinearHead::Gradient head_grad;
};

Reference cpu_loss(const ClassTree& tree, const LinearHead& head, const Input& in, float cross) {
  Reference r;
  r.value = semantic_loss(tree, head, in.semantics, in.labels, {1.0, double(cross)}, {}, nullptr, &r.grad,
                          &r.head_grad);
  return r;
}

void put(vk::Buffer& b, const void* data, size_t bytes) {
  b.ensure(bytes);
  if (bytes) b.upload(data, bytes);
}
std::vector<float> get(const vk::Buffer& b, size_t n, size_t offset = 0) {
  std::vector<float> out(n);
  if (n) b.download(out.data(), n * sizeof(float), offset * sizeof(float));
  return out;
}

// One image's device buffers.
struct Device {
  explicit Device(std::shared_ptr<vk::Context> ctx)
      : ctx(ctx), semantics(ctx, "semantics"), targets(ctx, "targets"), head(ctx, "head"),
        grad(ctx, "grad semantics"), head_grad(ctx, "head grad") {}
  void upload(const Input& in, const LinearHead& f) {
    put(semantics, in.semantics.data.data(), in.semantics.data.size() * sizeof(float));
    put(targets, in.targets.data(), in.targets.size() * sizeof(int32_t));
    put(head, f.parameters().data(), f.parameters().size() * sizeof(float));
  }
  std::shared_ptr<vk::Context> ctx;
  vk::Buffer semantics, targets, head, grad, head_grad;
};

double expect_close(const std::vector<float>& dev, const std::vector<float>& cpu, const std::string& what) {
  return testing::expect_within_tolerance(dev, cpu, what);
}

double rel(double dev, double cpu) { return std::abs(dev - cpu) / std::max(std::abs(cpu), 1e-30); }

struct Worst {
  double value = 0, grad = 0, dw = 0, db = 0;
};

// Both sides on one input; the device writes slots 1, 2 of 4 (0 and 3 must keep their values).
Worst compare(vk::SemanticLoss& loss, Device& d, const ClassTree& tree, const LinearHead& f, const Input& in,
              float cross, const std::string& what) {
  SCOPED_TRACE(what);
  const auto t0 = std::chrono::steady_clock::now();
  const Reference ref = cpu_loss(tree, f, in, cross);
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ(ref.value.pixels, in.counted);
  d.upload(in, f);
  vk::Buffer values(d.ctx, "values");
  const float sentinel[4] = {-7.f, -7.f, -7.f, -7.f};
  put(values, sentinel, sizeof sentinel);
  vk::Batch batch(d.ctx);
  loss.record(batch, d.semantics, d.targets, in.counted, in.semantics.width, in.semantics.height, 1.f, cross, d.head,
              d.grad, d.head_grad, values, 1);
  batch.submit_and_wait();
  const auto t2 = std::chrono::steady_clock::now();
  const std::vector<float> v = get(values, 4);
  EXPECT_EQ(v[0], -7.f);
  EXPECT_EQ(v[3], -7.f);
  Worst w;
  w.value = rel(v[1], ref.value.inter);
  EXPECT_LE(w.value, 1e-5) << "L_inter: device " << v[1] << " cpu " << ref.value.inter;
  if (cross != 0) {
    const double rc = rel(v[2], ref.value.cross);
    EXPECT_LE(rc, 1e-5) << "L_cross: device " << v[2] << " cpu " << ref.value.cross;
    w.value = std::max(w.value, rc);
  } else {
    EXPECT_EQ(v[2], 0.f);
  }
  w.grad = expect_close(get(d.grad, ref.grad.data.size()), ref.grad.data, "grad_semantics");
  if (cross != 0) {
    const size_t kd = ref.head_grad.weights.size();
    w.dw = expect_close(get(d.head_grad, kd), ref.head_grad.weights, "dL/dW");
    w.db = expect_close(get(d.head_grad, ref.head_grad.bias.size(), kd), ref.head_grad.bias, "dL/db");
  }
  std::printf("%-34s N %5u  L_inter %.7g  L_cross %.7g  rel %.2g; worst error / tolerance: grad %.3g, dW %.3g, "
              "db %.3g  (cpu %.0f ms, device %.0f ms)\n",
              what.c_str(), in.counted, v[1], v[2], w.value, w.grad, w.dw, w.db,
              std::chrono::duration<double, std::milli>(t1 - t0).count(),
              std::chrono::duration<double, std::milli>(t2 - t1).count());
  return w;
}

std::string name(const std::string& tree, int w, int h, float cross) {
  return tree + " " + std::to_string(w) + "x" + std::to_string(h) + " cross " + std::to_string(int(cross));
}

TEST(VulkanSemanticLoss, MatchesTheCpuWithReplicasTree) {
  HS_REQUIRE_VULKAN(ctx);
  const ClassTree& tree = replica_tree();
  vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
  Device d(ctx);
  const LinearHead f(tree.dims(), tree.num_classes(), 3);
  const int sizes[][2] = {{37, 29}, {64, 48}, {1, 1}, {7, 5}};
  unsigned seed = 1;
  for (const auto& sz : sizes)
    for (float cross : {0.f, 5.f})
      compare(loss, d, tree, f, random_input(tree, sz[0], sz[1], seed++), cross, name("replica", sz[0], sz[1], cross));
}

TEST(VulkanSemanticLoss, MatchesTheCpuWithScanNetsTree) {
  HS_REQUIRE_VULKAN(ctx);
  const ClassTree& tree = scannet_tree();
  vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
  Device d(ctx);
  const LinearHead f(tree.dims(), tree.num_classes(), 5);
  for (float cross : {0.f, 5.f})
    compare(loss, d, tree, f, random_input(tree, 64, 48, 40 + unsigned(cross)), cross, name("scannet", 64, 48, cross));
}

TEST(VulkanSemanticLoss, MatchesTheCpuWithSmallAndFlatTrees) {
  HS_REQUIRE_VULKAN(ctx);
  // The hand-made tree of the semantics tests: levels [2, 2], D = 4, K = 3 (void included).
  {
    const ClassTree tree = testing::small_tree();
    vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
    EXPECT_EQ(loss.plan(1, true).vec4s, 4u);
    Device d(ctx);
    const LinearHead f(tree.dims(), tree.num_classes(), 2);
    for (float cross : {0.f, 5.f})
      compare(loss, d, tree, f, random_input(tree, 19, 11, 50 + unsigned(cross)), cross,
              name("small D=4", 19, 11, cross));
  }
  // One level of K slots: D = K = 128 (the first 128 of ScanNet's classes: C = 32 vec4, the
  // widest register kernels) and D = K = 550 (the wide kernels: 3 pixels per sub-block, 7
  // classes per head workgroup).
  std::vector<ClassInfo> first128 = scannet_tree().class_list();
  first128.resize(128);
  for (const ClassTree& tree : {ClassTree::flat(first128), ClassTree::flat(scannet_tree().class_list())}) {
    vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
    EXPECT_EQ(loss.plan(1, true).vec4s, tree.dims() == 128 ? 32u : 0u);
    Device d(ctx);
    const LinearHead f(tree.dims(), tree.num_classes(), 7);
    const int w = tree.dims() > 200 ? 11 : 23, h = tree.dims() > 200 ? 7 : 13;
    for (float cross : {0.f, 5.f})
      compare(loss, d, tree, f, random_input(tree, w, h, 60 + unsigned(cross)), cross,
              name("flat D=" + std::to_string(tree.dims()), w, h, cross));
  }
}

TEST(VulkanSemanticLoss, SeveralHeadDispatchesAndRepeatsAreIdentical) {
  HS_REQUIRE_VULKAN(ctx);
  const ClassTree& tree = replica_tree();
  vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
  const vk::SemanticLoss::Plan plain = loss.plan(64 * 48, true);
  loss.set_max_slots(5);  // F's gradient over ceil(chunks / 5) accumulating dispatches
  const vk::SemanticLoss::Plan few = loss.plan(64 * 48, true);
  EXPECT_EQ(plain.slots, plain.chunks);
  EXPECT_EQ(plain.head_dispatches, 1u);
  EXPECT_EQ(few.slots, 5u);
  EXPECT_EQ(few.chunks, plain.chunks);
  EXPECT_EQ(few.head_dispatches, (few.chunks + 4) / 5);
  EXPECT_GE(few.head_dispatches, 3u);
  EXPECT_NE(few.chunks % 5, 0u);  // the last dispatch covers fewer slots
  Device d(ctx);
  const LinearHead f(tree.dims(), tree.num_classes(), 11);
  const Input in = random_input(tree, 64, 48, 77);
  compare(loss, d, tree, f, in, 5.f, "replica 64x48 cross 5, 5 slots");
  const std::vector<float> g1 = get(d.grad, in.semantics.data.size());
  const std::vector<float> h1 = get(d.head_grad, f.parameters().size());
  // The same call again: bitwise the same results (fixed orders, no atomics).
  vk::Buffer values(ctx, "values");
  values.ensure(2 * sizeof(float));
  vk::Batch batch(ctx);
  loss.record(batch, d.semantics, d.targets, in.counted, 64, 48, 1.f, 5.f, d.head, d.grad, d.head_grad, values, 0);
  batch.submit_and_wait();
  EXPECT_TRUE(get(d.grad, g1.size()) == g1);
  EXPECT_TRUE(get(d.head_grad, h1.size()) == h1);

  // The wide kernels (D = 550) the same way: chunks of 9 pixels (3 sub-blocks of 3), 4 slots.
  const ClassTree wide = ClassTree::flat(scannet_tree().class_list());
  vk::SemanticLoss wide_loss(ctx, vk::SemanticLossTables::of(wide));
  wide_loss.set_chunk_pixels(9);
  wide_loss.set_max_slots(4);
  const vk::SemanticLoss::Plan wp = wide_loss.plan(11 * 7, true);
  EXPECT_EQ(wp.vec4s, 0u);
  EXPECT_EQ(wp.chunk_pixels, 9u);
  EXPECT_EQ(wp.chunks, 9u);
  EXPECT_EQ(wp.head_dispatches, 3u);
  Device dw(ctx);
  const LinearHead fw(wide.dims(), wide.num_classes(), 23);
  compare(wide_loss, dw, wide, fw, random_input(wide, 11, 7, 78), 5.f, "flat D=550 11x7 cross 5, 4 slots");
}

// One chunk of 20000 pixels: each invocation of semantic_loss_head_d32 loops over 20000 pixels,
// within lavapipe's 65535 loop iterations only because its per-channel loops are unrolled (else
// about 25 per pixel; lavapipe would stop them silently and F's gradient would be wrong). A
// chunk past the limit is refused on lavapipe.
TEST(VulkanSemanticLoss, LongChunksStayWithinTheLoopLimit) {
  HS_REQUIRE_VULKAN(ctx);
  const ClassTree& tree = replica_tree();
  vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
  loss.set_chunk_pixels(20000);
  const vk::SemanticLoss::Plan p = loss.plan(200 * 100, true);
  EXPECT_EQ(p.chunks, 1u);
  Device d(ctx);
  const LinearHead f(tree.dims(), tree.num_classes(), 19);
  compare(loss, d, tree, f, random_input(tree, 200, 100, 91), 5.f, "replica 200x100 cross 5, one chunk");
  if (ctx->info().type == "cpu") {
    loss.set_chunk_pixels(70000);
    const Input big = random_input(tree, 300, 240, 92);
    d.upload(big, f);
    vk::Buffer values(ctx, "values");
    values.ensure(2 * sizeof(float));
    vk::Batch batch(ctx);
    try {
      loss.record(batch, d.semantics, d.targets, big.counted, 300, 240, 1.f, 5.f, d.head, d.grad, d.head_grad, values,
                  0);
      ADD_FAILURE() << "a chunk of 70000 pixels was accepted on lavapipe";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("65535"), std::string::npos) << e.what();
      std::printf("refused: %s\n", e.what());
    }
  }
}

TEST(VulkanSemanticLoss, NothingCountedGivesZeros) {
  HS_REQUIRE_VULKAN(ctx);
  const ClassTree& tree = replica_tree();
  vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
  Device d(ctx);
  const LinearHead f(tree.dims(), tree.num_classes(), 3);
  const Input in = random_input(tree, 37, 29, 9, true);
  ASSERT_EQ(in.counted, 0u);
  const Reference ref = cpu_loss(tree, f, in, 5.f);
  EXPECT_EQ(ref.value.pixels, 0u);
  d.upload(in, f);
  // Garbage in the outputs first: all of it must become 0.
  const std::vector<float> junk(in.semantics.data.size(), 3.f);
  put(d.grad, junk.data(), junk.size() * sizeof(float));
  put(d.head_grad, junk.data(), f.parameters().size() * sizeof(float));
  vk::Buffer values(ctx, "values");
  const float init[3] = {5.f, 5.f, 5.f};
  put(values, init, sizeof init);
  vk::Batch batch(ctx);
  loss.record(batch, d.semantics, d.targets, 0, 37, 29, 1.f, 5.f, d.head, d.grad, d.head_grad, values, 1);
  batch.submit_and_wait();
  const std::vector<float> v = get(values, 3);
  EXPECT_EQ(v[0], 5.f);
  EXPECT_EQ(v[1], 0.f);
  EXPECT_EQ(v[2], 0.f);
  for (float g : get(d.grad, junk.size())) ASSERT_EQ(g, 0.f);
  for (float g : get(d.head_grad, f.parameters().size())) ASSERT_EQ(g, 0.f);
  // An empty image: zeros too.
  vk::Batch empty(ctx);
  put(values, init, sizeof init);
  loss.record(empty, d.semantics, d.targets, 0, 0, 0, 1.f, 0.f, d.head, d.grad, d.head_grad, values, 0);
  empty.submit_and_wait();
  const std::vector<float> e = get(values, 3);
  EXPECT_EQ(e[0], 0.f);
  EXPECT_EQ(e[1], 0.f);
  EXPECT_EQ(e[2], 5.f);
}

TEST(VulkanSemanticLoss, TwoCallsInOneBatchKeepEachOthersValues) {
  HS_REQUIRE_VULKAN(ctx);
  const ClassTree& tree = replica_tree();
  vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));  // one object: its scratch is reused in order
  const LinearHead f(tree.dims(), tree.num_classes(), 13);
  const Input ia = random_input(tree, 64, 48, 21), ib = random_input(tree, 37, 29, 22);
  const Reference ra = cpu_loss(tree, f, ia, 5.f), rb = cpu_loss(tree, f, ib, 0.f);
  Device a(ctx), b(ctx);
  a.upload(ia, f);
  b.upload(ib, f);
  vk::Buffer values(ctx, "values");
  const float init[5] = {-1.f, -1.f, 42.f, -1.f, -1.f};
  put(values, init, sizeof init);
  vk::Batch batch(ctx);
  // The larger image (with the cross term) first, then the smaller one over the same scratch.
  loss.record(batch, a.semantics, a.targets, ia.counted, 64, 48, 1.f, 5.f, a.head, a.grad, a.head_grad, values, 3);
  loss.record(batch, b.semantics, b.targets, ib.counted, 37, 29, 1.f, 0.f, b.head, b.grad, b.head_grad, values, 0);
  batch.submit_and_wait();
  const std::vector<float> v = get(values, 5);
  EXPECT_LE(rel(v[3], ra.value.inter), 1e-5);
  EXPECT_LE(rel(v[4], ra.value.cross), 1e-5);
  EXPECT_LE(rel(v[0], rb.value.inter), 1e-5);
  EXPECT_EQ(v[1], 0.f);
  EXPECT_EQ(v[2], 42.f);
  expect_close(get(a.grad, ra.grad.data.size()), ra.grad.data, "grad_semantics of slot 3");
  expect_close(get(a.head_grad, ra.head_grad.weights.size()), ra.head_grad.weights, "dL/dW of slot 3");
  expect_close(get(a.head_grad, ra.head_grad.bias.size(), ra.head_grad.weights.size()), ra.head_grad.bias,
               "dL/db of slot 3");
  expect_close(get(b.grad, rb.grad.data.size()), rb.grad.data, "grad_semantics of slot 0");
}

TEST(VulkanSemanticLoss, BadTablesAndBuffersThrow) {
  HS_REQUIRE_VULKAN(ctx);
  const vk::SemanticLossTables good = vk::SemanticLossTables::of(replica_tree());
  EXPECT_NO_THROW(vk::SemanticLoss(ctx, good));
  auto broken = [&](auto change) {
    vk::SemanticLossTables t = good;
    change(t);
    return t;
  };
  EXPECT_THROW(vk::SemanticLoss(ctx, broken([](auto& t) { t.level_size.back() += 1; })), Error);  // block past D
  EXPECT_THROW(vk::SemanticLoss(ctx, broken([](auto& t) { t.level_offset[0] = -1; })), Error);
  EXPECT_THROW(vk::SemanticLoss(ctx, broken([](auto& t) { t.class_code[3] = 99; })), Error);     // code past block
  EXPECT_THROW(vk::SemanticLoss(ctx, broken([](auto& t) { t.class_code.pop_back(); })), Error);
  EXPECT_THROW(vk::SemanticLoss(ctx, broken([](auto& t) { t.level_size.pop_back(); })), Error);
  EXPECT_THROW(vk::SemanticLoss(ctx, broken([](auto& t) { t.classes = 0; })), Error);
  EXPECT_THROW(vk::SemanticLoss(ctx, broken([](auto& t) { t.dims = 4096; })), Error);  // more than staged

  const ClassTree& tree = replica_tree();
  vk::SemanticLoss loss(ctx, good);
  Device d(ctx);
  const LinearHead f(tree.dims(), tree.num_classes(), 3);
  const Input in = random_input(tree, 20, 10, 5);
  d.upload(in, f);
  vk::Buffer values(ctx, "values");
  values.ensure(2 * sizeof(float));
  const uint32_t slots = uint32_t(values.size() / sizeof(float));
  vk::Batch batch(ctx);
  auto call = [&](int w, int h, uint32_t counted, float cross, uint32_t slot) {
    loss.record(batch, d.semantics, d.targets, counted, w, h, 1.f, cross, d.head, d.grad, d.head_grad, values, slot);
  };
  EXPECT_THROW(call(20, 10, in.counted, 5.f, slots - 1), Error);  // values without slot + 2 floats
  EXPECT_THROW(call(200, 100, in.counted, 5.f, 0), Error);        // inputs smaller than the image
  EXPECT_THROW(call(-1, 10, 0, 5.f, 0), Error);
  EXPECT_THROW(call(20, 10, 201, 5.f, 0), Error);                 // more counted than pixels
  vk::Buffer small_head(ctx, "small head");
  small_head.ensure(256);
  EXPECT_THROW(loss.record(batch, d.semantics, d.targets, in.counted, 20, 10, 1.f, 5.f, small_head, d.grad,
                           d.head_grad, values, 0),
               Error);
  // Without the cross term the head is not read: any buffer will do.
  EXPECT_NO_THROW(loss.record(batch, d.semantics, d.targets, in.counted, 20, 10, 1.f, 0.f, small_head, d.grad,
                              d.head_grad, values, 0));
  batch.submit_and_wait();
}

// Informative: the plans at 1200 x 680, and the time of record() + submit at 300 x 170 with
// Replica's tree and the cross term next to the CPU's semantic_loss on the same input.
TEST(VulkanSemanticLoss, PlansAndTimeAtReplicaSizes) {
  HS_REQUIRE_VULKAN(ctx);
  for (const ClassTree* tree : {&replica_tree(), &scannet_tree()}) {
    vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(*tree));
    const vk::SemanticLoss::Plan p = loss.plan(1200 * 680, true);
    std::printf("plan 1200x680 D %d K %d: %u vec4 registers, %u classes/head group, %u chunks of %u px, %u slots, "
                "%u head dispatch(es), scratch %.1f MB, max loops %llu\n",
                tree->dims(), tree->num_classes(), p.vec4s, p.cb2, p.chunks, p.chunk_pixels, p.slots,
                p.head_dispatches, double(p.scratch_bytes) / 1e6, (unsigned long long)p.max_loops);
    EXPECT_LT(p.scratch_bytes, 100u << 20);
    EXPECT_LT(p.max_loops, 40000u);
  }
  const ClassTree& tree = replica_tree();
  vk::SemanticLoss loss(ctx, vk::SemanticLossTables::of(tree));
  Device d(ctx);
  const LinearHead f(tree.dims(), tree.num_classes(), 17);
  const Input in = random_input(tree, 300, 170, 31);
  compare(loss, d, tree, f, in, 5.f, "replica 300x170 cross 5");  // also sizes the buffers
  vk::Buffer values(ctx, "values");
  values.ensure(2 * sizeof(float));
  std::vector<double> dev_ms, cpu_ms;
  vk::Batch batch(ctx);
  for (int i = 0; i < 3; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    loss.record(batch, d.semantics, d.targets, in.counted, 300, 170, 1.f, 5.f, d.head, d.grad, d.head_grad, values, 0);
    batch.submit_and_wait();
    auto t1 = std::chrono::steady_clock::now();
    const Reference r = cpu_loss(tree, f, in, 5.f);
    auto t2 = std::chrono::steady_clock::now();
    dev_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    cpu_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
  std::sort(dev_ms.begin(), dev_ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  std::printf("300x170 replica, cross on: record + submit median %.1f ms (min %.1f, max %.1f) on %s; CPU semantic_loss "
              "median %.1f ms (min %.1f, max %.1f)\n",
              dev_ms[1], dev_ms[0], dev_ms[2], ctx->info().name.c_str(), cpu_ms[1], cpu_ms[0], cpu_ms[2]);
}

}  // namespace
}  // namespace hierslam
