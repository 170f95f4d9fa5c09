// The Vulkan map optimizer (the mapping iteration on the device: loss, backward, Adam, prune)
// against the host loop on the CPU backend, the reference: the same views, iterations and
// prunes give the same losses, the same survivors and the same parameters. Skips without a
// Vulkan device.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

#include "slam/mapping/mapper.h"
#include "slam/slam_scene.h"
#include "train/map_optimizer.h"
#include "train/semantic_term.h"

using namespace hierslam;
using train::MapOptimizer;
using train::MapOptimizerSetup;

namespace {

std::unique_ptr<Rasterizer> vulkan_or_null(std::string& why) {
  try {
    return make_vulkan_rasterizer();
  } catch (const Error& e) {
    why = e.what();
    return nullptr;
  }
}

struct Views {
  std::vector<Frame> frames;
  std::vector<Camera> cameras;
};

Views views_of(const SynthScene& scene, int count) {
  Views v;
  for (int i = 0; i < count; ++i) {
    v.frames.push_back(scene.frame(size_t(i)));
    v.cameras.push_back(Camera{v.frames.back().intrinsics, se3_inverse(*v.frames.back().gt_camera_to_world)});
  }
  // A hole in the depth of the last view and a NaN: pixels without a valid observation.
  ImageF& d = v.frames.back().depth;
  for (int y = 10; y < 20; ++y)
    for (int x = 5; x < 25; ++x) d.at(x, y, 0) = 0.f;
  d.at(30, 30, 0) = std::numeric_limits<float>::quiet_NaN();
  return v;
}

// The map of frame 0 with Gaussians the prunes must remove: faint, huge, NaN.
GaussianMap map_to_optimise(const SynthScene& scene, int semantic_dims) {
  GaussianMap seeded = hierslam::testing::seeded_map(scene, 0.f);
  GaussianMap map(semantic_dims);
  std::vector<float> emb(static_cast<size_t>(semantic_dims));
  for (size_t i = 0; i < seeded.size(); ++i) {
    for (int k = 0; k < semantic_dims; ++k) emb[size_t(k)] = 0.1f * float((i + size_t(k)) % 7) - 0.3f;
    float logit = seeded.opacity_logits()[i], log_r = seeded.log_radii()[i];
    float mean[3] = {seeded.means()[3 * i], seeded.means()[3 * i + 1], seeded.means()[3 * i + 2]};
    if (i % 97 == 5) logit = -9.f;                 // opacity 1e-4 < 0.005
    if (i % 131 == 7) log_r = std::log(5.f);       // radius 5 m > 0.1 x 2 m
    if (i == 333) mean[0] = std::numeric_limits<float>::quiet_NaN();
    if (i == 334) mean[2] = std::numeric_limits<float>::infinity();
    map.add(mean, log_r, &seeded.colors()[3 * i], logit, emb.data());
  }
  return map;
}

// A stand-in semantic term with a host form only: 0.5 mean (s - t)^2 against a fixed target
// per channel, on every view.
class L2SemanticTerm final : public train::SemanticTerm {
 public:
  bool applies_to(int) const override { return true; }
  double host_loss(int, int, const ImageF& s, ImageF* grad) override {
    *grad = ImageF(s.width, s.height, s.channels);
    double loss = 0;
    const double n = double(s.data.size());
    for (size_t i = 0; i < s.data.size(); ++i) {
      const double t = 0.05 * double(i % size_t(s.channels)), r = double(s.data[i]) - t;
      loss += 0.5 * r * r / n;
      grad->data[i] = float(r / n);
    }
    return loss;
  }
};

struct Outcome {
  std::vector<double> losses;
  std::vector<size_t> pruned;
  std::vector<std::vector<unsigned char>> removed;  // each prune's flags
  GaussianMap map;
};

// `map`: the map the optimizer was made for (the host optimizer works on it in place).
Outcome optimise(MapOptimizer& opt, GaussianMap& map, const Views& views, int iterations) {
  Outcome out{{}, {}, {}, GaussianMap(map.semantic_dims())};
  for (size_t v = 0; v < views.frames.size(); ++v)
    opt.add_view(views.frames[v].color, views.frames[v].depth, views.cameras[v]);
  const float max_logit = float(std::log(0.005 / 0.995)), max_log_r = float(std::log(0.2));
  for (int it = 0; it < iterations; ++it) {
    out.losses.push_back(opt.iterate(it % int(views.frames.size())).total);
    if (it == 0 || it == iterations / 2) {
      out.removed.emplace_back();
      out.pruned.push_back(opt.prune(max_logit, max_log_r, &out.removed.back()));
      EXPECT_EQ(size_t(std::count(out.removed.back().begin(), out.removed.back().end(), 1)), out.pruned.back());
    }
  }
  opt.finish(map);
  out.map = map;
  return out;
}

// Adam moves a parameter by about lr per step whatever its gradient, so parameters are
// compared in units of lr x steps: a missing or doubled step shows as a difference near 1.
// Float gradients (atomics, SSIM in float) give tiny differences (measured on lavapipe: at
// most 0.0008 lr x steps), except where a gradient is ~0 and its sign is noise; those are few.
void expect_close_params(const float* dev, const float* cpu, size_t n, double lr, int steps,
                         const char* what) {
  const double unit = lr * steps;
  size_t loose = 0;
  double worst = 0;
  size_t worst_at = 0;
  for (size_t i = 0; i < n; ++i) {
    const double d = std::abs(double(dev[i]) - double(cpu[i])) / unit;
    if (!(d <= 0.005)) ++loose;
    if (!(d <= worst)) worst = d, worst_at = i;
  }
  EXPECT_LE(double(loose), 0.002 * double(n) + 1) << what << ": " << loose << " of " << n
                                                   << " differ by more than 0.5 % of lr x steps";
  EXPECT_LT(worst, 0.05) << what << "[" << worst_at << "] device " << dev[worst_at] << " cpu "
                        << cpu[worst_at] << " (" << worst << " x lr x steps)";
}

void compare(const Outcome& dev, const Outcome& cpu, const MappingLearningRates& a, int steps) {
  ASSERT_EQ(dev.pruned, cpu.pruned);
  ASSERT_EQ(dev.removed, cpu.removed);
  ASSERT_EQ(dev.map.size(), cpu.map.size());
  ASSERT_EQ(dev.losses.size(), cpu.losses.size());
  for (size_t i = 0; i < cpu.losses.size(); ++i)
    EXPECT_NEAR(dev.losses[i], cpu.losses[i], 1e-4 * std::abs(cpu.losses[i])) << "iteration " << i;
  const size_t N = cpu.map.size(), D = size_t(cpu.map.semantic_dims());
  expect_close_params(dev.map.means(), cpu.map.means(), 3 * N, a.means, steps, "means");
  expect_close_params(dev.map.log_radii(), cpu.map.log_radii(), N, a.log_radii, steps, "log_radii");
  expect_close_params(dev.map.colors(), cpu.map.colors(), 3 * N, a.colors, steps, "colors");
  expect_close_params(dev.map.opacity_logits(), cpu.map.opacity_logits(), N, a.opacity, steps, "opacity_logits");
  if (D) expect_close_params(dev.map.semantics(), cpu.map.semantics(), D * N, a.semantics, steps, "semantics");
}

class VulkanMapping : public ::testing::Test {
 protected:
  void SetUp() override {
    raster_ = vulkan_or_null(why_);
    if (!raster_) GTEST_SKIP() << "no Vulkan device: " << why_;
    // One OpenMP thread: the CPU reference does not depend on it and is spared a loaded
    // machine's barrier waits.
    threads_ = omp_get_max_threads();
    omp_set_num_threads(1);
  }
  void TearDown() override {
    if (raster_) omp_set_num_threads(threads_);
  }
  std::unique_ptr<Rasterizer> raster_;
  std::string why_;
  int threads_ = 1;
};

// Both optimizers on the same map, views and iterations.
struct Pair {
  Outcome cpu, dev;
};
Pair run_both(Rasterizer& vulkan, const GaussianMap& start, const Views& views, int iterations,
              const RasterSettings& settings, bool semantics) {
  L2SemanticTerm l2;
  MapOptimizerSetup setup;
  setup.raster = settings;
  setup.semantic = semantics ? &l2 : nullptr;
  auto cpu_raster = make_cpu_rasterizer();
  GaussianMap cpu_map = start, dev_map = start;
  auto host = train::make_host_map_optimizer(cpu_map, *cpu_raster, setup);
  Pair p;
  p.cpu = optimise(*host, cpu_map, views, iterations);
  auto device = train::make_map_optimizer(dev_map, vulkan, setup);
  if (!device->on_device()) throw Error("the Vulkan backend has no device map optimizer");
  p.dev = optimise(*device, dev_map, views, iterations);
  return p;
}

MapOptimizerSetup plain_setup() { return MapOptimizerSetup{}; }

}  // namespace

TEST_F(VulkanMapping, DeviceOptimizerMatchesTheHostLoop) {
  const SynthScene scene = hierslam::testing::small_scene(64, 48, 4);
  const Views views = views_of(scene, 3);
  const int iterations = 10;
  const Pair p = run_both(*raster_, map_to_optimise(scene, 0), views, iterations, RasterSettings{}, false);
  ASSERT_GT(p.cpu.pruned[0], 3u) << "the test map has Gaussians to prune";
  compare(p.dev, p.cpu, MappingLearningRates{}, iterations);

  // The device copy was downloaded into the map: the Vulkan backend renders it as the CPU does.
  auto cpu_raster = make_cpu_rasterizer();
  const RenderResult rv = raster_->forward(p.dev.map, views.cameras[0], RasterSettings{});
  const RenderResult rc = cpu_raster->forward(p.dev.map, views.cameras[0], RasterSettings{});
  double worst = 0;
  for (size_t i = 0; i < rc.color.data.size(); ++i)
    worst = std::max(worst, double(std::abs(rv.color.data[i] - rc.color.data[i])));
  EXPECT_LT(worst, 1e-4);
}

TEST_F(VulkanMapping, IterationsSendOnlyCountersOverTheBus) {
  // What crosses between host and device per iteration: the device loop reads the key count,
  // the visible count and the loss (12 bytes); the host loop on the same backend
  // moves the images, their gradients, the parameters' gradients and the map.
  const SynthScene scene = hierslam::testing::small_scene(64, 48, 3);
  const Views views = views_of(scene, 2);
  const int iterations = 4;
  auto per_iteration = [&](MapOptimizer& opt) {
    for (size_t v = 0; v < views.frames.size(); ++v)
      opt.add_view(views.frames[v].color, views.frames[v].depth, views.cameras[v]);
    const uint64_t before = raster_->transferred_bytes();
    for (int it = 0; it < iterations; ++it) opt.iterate(it % 2);
    return double(raster_->transferred_bytes() - before) / iterations;
  };
  GaussianMap map = map_to_optimise(scene, 0);
  auto device = train::make_map_optimizer(map, *raster_, plain_setup());
  ASSERT_TRUE(device->on_device());
  const double device_bytes = per_iteration(*device);
  device->finish(map);
  auto host = train::make_host_map_optimizer(map, *raster_, plain_setup());
  const double host_bytes = per_iteration(*host);
  std::printf("bytes per mapping iteration: device loop %.0f, host loop %.0f (%zu Gaussians, 64x48)\n",
              device_bytes, host_bytes, map.size());
  EXPECT_LE(device_bytes, 64.0);
  EXPECT_GT(host_bytes, 64.0 * 48 * 4 * 7);  // at least the five forward images
}

TEST_F(VulkanMapping, SemanticChannelsAndTheirLossMatchTheHostLoop) {
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 3);
  const Views views = views_of(scene, 2);
  const int iterations = 6;
  RasterSettings settings;
  settings.render_semantics = true;
  const Pair p = run_both(*raster_, map_to_optimise(scene, 5), views, iterations, settings, true);
  compare(p.dev, p.cpu, MappingLearningRates{}, iterations);
}

TEST_F(VulkanMapping, SemanticGroupStepsWithoutASemanticLoss) {
  // Rendered channels without a semantic loss: records of 10 + D values with no semantic
  // gradient, the semantic group stepping on zeros, as on the host.
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 3);
  const Views views = views_of(scene, 2);
  RasterSettings settings;
  settings.render_semantics = true;
  const Pair p = run_both(*raster_, map_to_optimise(scene, 3), views, 4, settings, false);
  compare(p.dev, p.cpu, MappingLearningRates{}, 4);
}

TEST_F(VulkanMapping, BadViewsAreClearErrors) {
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 2);
  const Views views = views_of(scene, 1);
  GaussianMap map = map_to_optimise(scene, 0);
  auto opt = train::make_map_optimizer(map, *raster_, plain_setup());
  ASSERT_TRUE(opt->on_device());
  const ImageF small(40, 40, 3);
  try {
    opt->add_view(small, views.frames[0].depth, views.cameras[0]);
    FAIL() << "a view of the wrong size was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("40x40x3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(opt->iterate(0), Error);  // no view yet
  EXPECT_EQ(opt->add_view(views.frames[0].color, views.frames[0].depth, views.cameras[0]), 0);
  EXPECT_GT(opt->iterate(0).total, 0.0);
  EXPECT_EQ(opt->size(), map.size());
}

namespace {

// The tree form of a semantic term with what a test gives it: the tables, one view's
// targets, the weights and possibly no F.
class GivenTreeTerm final : public train::SemanticTerm, public train::TreeLossForm {
 public:
  GivenTreeTerm(train::SemanticLossTables tables, ImageI32 targets, SemanticLossWeights weights)
      : tables_(std::move(tables)), targets_(std::move(targets)), weights_(weights) {}
  bool applies_to(int view) const override { return view == 0; }
  double host_loss(int, int, const ImageF&, ImageF*) override { throw Error("the host form was used"); }
  TreeLossForm* tree_form() override { return this; }
  const train::SemanticLossTables& tables() const override { return tables_; }
  ImageI32 targets(int, size_t* counted) const override {
    *counted = 1;
    return targets_;
  }
  SemanticLossWeights weights(int) const override { return weights_; }
  const float* head() const override { return nullptr; }
  double step(int, const train::SemanticTermResult&) override { return 0; }

 private:
  train::SemanticLossTables tables_;
  ImageI32 targets_;
  SemanticLossWeights weights_;
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return std::string(e.what());
  }
  return std::string("no error");
}

}  // namespace

TEST_F(VulkanMapping, BadSemanticInputsAreClearErrors) {
  const ClassTree tree = ClassTree::load(std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json");
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 2);
  const Views views = views_of(scene, 1);
  MapOptimizerSetup setup;
  setup.raster.render_semantics = true;
  GaussianMap map = map_to_optimise(scene, tree.dims());
  const ImageI32 targets = semantic_targets(tree, views.frames[0].labels);
  SemanticLossWeights inter_only;
  inter_only.cross = 0;

  // A tree of another width than the map's embeddings.
  train::SemanticLossTables wrong = train::SemanticLossTables::of(tree);
  wrong.dims += 1;
  GivenTreeTerm wide(wrong, targets, inter_only);
  setup.semantic = &wide;
  EXPECT_NE(message_of([&] { train::make_map_optimizer(map, *raster_, setup); }).find("D = " + std::to_string(tree.dims() + 1)),
            std::string::npos);
  // Targets of another size than the view.
  GivenTreeTerm small(train::SemanticLossTables::of(tree), ImageI32(40, 40, 1), inter_only);
  setup.semantic = &small;
  {
    auto opt = train::make_map_optimizer(map, *raster_, setup);
    EXPECT_NE(message_of([&] { opt->add_view(views.frames[0].color, views.frames[0].depth, views.cameras[0]); })
                  .find("40x40x1"),
              std::string::npos);
  }
  // A cross term without F's parameters.
  SemanticLossWeights with_cross;
  with_cross.cross = 1;
  GivenTreeTerm headless(train::SemanticLossTables::of(tree), targets, with_cross);
  setup.semantic = &headless;
  auto opt = train::make_map_optimizer(map, *raster_, setup);
  ASSERT_TRUE(opt->on_device());
  opt->add_view(views.frames[0].color, views.frames[0].depth, views.cameras[0]);
  EXPECT_NE(message_of([&] { opt->iterate(0); }).find("F's parameters"), std::string::npos);
}

TEST_F(VulkanMapping, TheOptimizerHoldsTheResidentMapUntilFinish) {
  // Until finish() the resident map is the optimizer's copy, ahead of the host's: the
  // rasterizer refuses to render and no second device loop starts; after it both work again.
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 2);
  const Views views = views_of(scene, 1);
  GaussianMap map = map_to_optimise(scene, 0);
  auto opt = train::make_map_optimizer(map, *raster_, plain_setup());
  opt->add_view(views.frames[0].color, views.frames[0].depth, views.cameras[0]);
  opt->iterate(0);
  EXPECT_NE(message_of([&] { raster_->forward(map, views.cameras[0], RasterSettings{}); })
                .find("while a device map optimizer holds the resident map"),
            std::string::npos);
  GaussianMap other = map;
  EXPECT_NE(message_of([&] { train::make_map_optimizer(other, *raster_, plain_setup()); }).find("cannot start"),
            std::string::npos);
  opt->finish(map);
  EXPECT_NO_THROW(raster_->forward(map, views.cameras[0], RasterSettings{}));
}

TEST_F(VulkanMapping, PruningEverythingLeavesAnEmptyMapThatStillIterates) {
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 2);
  const Views views = views_of(scene, 1);
  GaussianMap map = map_to_optimise(scene, 2);
  const size_t n = map.size();
  auto opt = train::make_map_optimizer(map, *raster_, plain_setup());
  ASSERT_TRUE(opt->on_device());
  opt->add_view(views.frames[0].color, views.frames[0].depth, views.cameras[0]);
  const double first = opt->iterate(0).total;
  EXPECT_EQ(opt->prune(1e30f, -1e30f), n);  // every opacity below, every radius above
  EXPECT_EQ(opt->size(), 0u);
  // Nothing rendered: the loss is the observation against black and zero depth.
  const double empty = opt->iterate(0).total;
  EXPECT_TRUE(std::isfinite(empty));
  EXPECT_GT(empty, first);
  opt->finish(map);
  EXPECT_EQ(map.size(), 0u);
  EXPECT_EQ(map.semantic_dims(), 2);
}

namespace {

// A mapping step with the hierarchical semantic loss through optimize_map: on the CPU the
// host loop uses the term's host form (SemanticTrainer::mapping_iteration); on Vulkan the
// optimizer computes the loss on the device from its tree form (targets up once, F's
// parameters up and its gradient down each iteration) and the trainer steps F. Same map, same
// F after the step. `semantic_pixels` > 0: the loss of each iteration on a random pixel set,
// drawn by both (on the device: its targets by a kernel, its count on the host); `every` > 1:
// the loss on every every-th iteration alone (mapping.semantic_every).
void expect_device_semantic_step_matches_host(Rasterizer& vulkan, int semantic_pixels, int every = 1) {
  const ClassTree tree = ClassTree::load(std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json");
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 3);  // Replica's classes
  std::vector<slam::WindowView> window;
  for (int i = 0; i < 2; ++i) {
    const Frame f = scene.frame(size_t(i));
    window.push_back({f.color, f.depth, Camera{f.intrinsics, se3_inverse(*f.gt_camera_to_world)}, f.labels});
  }
  GaussianMap start = map_to_optimise(scene, tree.dims());
  MappingConfig mc;
  mc.iterations = 8;  // the cross term switches on at round(14 / 60 x 8) = 2
  mc.prune_iterations = {0, 4};
  mc.semantic_pixels = semantic_pixels;
  mc.semantic_every = every;
  SemanticTrainer::Settings ts;
  ts.mapping_iterations = mc.iterations;

  auto cpu_raster = make_cpu_rasterizer();
  GaussianMap cpu_map = start, dev_map = start;
  SemanticTrainer cpu_trainer(tree, ts), dev_trainer(tree, ts);
  const slam::MappingStats cs = slam::optimize_map(cpu_map, window, *cpu_raster, mc, 2.0, 7, 0, &cpu_trainer);
  const slam::MappingStats ds = slam::optimize_map(dev_map, window, vulkan, mc, 2.0, 7, 0, &dev_trainer);
  ASSERT_TRUE(ds.on_device);
  EXPECT_EQ(ds.pruned, cs.pruned);
  ASSERT_EQ(dev_map.size(), cpu_map.size());
  EXPECT_NEAR(ds.semantic_loss, cs.semantic_loss, 1e-4 * std::abs(cs.semantic_loss));
  EXPECT_NEAR(ds.final_loss, cs.final_loss, 1e-4 * std::abs(cs.final_loss));
  const MappingLearningRates a;
  const size_t N = cpu_map.size(), D = size_t(tree.dims());
  expect_close_params(dev_map.means(), cpu_map.means(), 3 * N, a.means, mc.iterations, "means");
  expect_close_params(dev_map.colors(), cpu_map.colors(), 3 * N, a.colors, mc.iterations, "colors");
  expect_close_params(dev_map.semantics(), cpu_map.semantics(), D * N, a.semantics, mc.iterations, "semantics");
  // F: Adam with lr 5e-4 over the iterations with the cross term on.
  const auto& fc = cpu_trainer.head().parameters();
  const auto& fd = dev_trainer.head().parameters();
  ASSERT_EQ(fd.size(), fc.size());
  expect_close_params(fd.data(), fc.data(), fc.size(), ts.head_learning_rate, mc.iterations, "F");
  double moved = 0;
  const SemanticTrainer untouched(tree, ts);
  for (size_t i = 0; i < fc.size(); ++i) moved = std::max(moved, double(std::abs(fc[i] - untouched.head().parameters()[i])));
  EXPECT_GT(moved, 0.5 * ts.head_learning_rate) << "F was trained";
}

}  // namespace

TEST_F(VulkanMapping, SemanticLossOnTheDeviceMatchesTheHostTrainer) {
  expect_device_semantic_step_matches_host(*raster_, 0);
}

TEST_F(VulkanMapping, SemanticLossOnSampledPixelsOnTheDeviceMatchesTheHostTrainer) {
  expect_device_semantic_step_matches_host(*raster_, 48 * 40 / 4);
}

TEST_F(VulkanMapping, SemanticLossOnEveryOtherIterationOnTheDeviceMatchesTheHostTrainer) {
  expect_device_semantic_step_matches_host(*raster_, 48 * 40 / 2, 2);
}

// mapping.semantic_every on the host loop: the iterations between the semantic ones render no
// semantic channels and leave the embeddings and F as they were, while colour and depth train.
TEST(HostMapping, SemanticEveryStepsTheEmbeddingsOnlyOnItsIterations) {
  const ClassTree tree = ClassTree::load(std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json");
  const SynthScene scene = hierslam::testing::small_scene(48, 40, 3);
  std::vector<slam::WindowView> window;
  for (int i = 0; i < 2; ++i) {
    const Frame f = scene.frame(size_t(i));
    window.push_back({f.color, f.depth, Camera{f.intrinsics, se3_inverse(*f.gt_camera_to_world)}, f.labels});
  }
  const GaussianMap start = map_to_optimise(scene, tree.dims());
  SemanticTrainer::Settings ts;
  ts.mapping_iterations = 8;  // one schedule for every run below
  auto raster = make_cpu_rasterizer();
  struct Result {
    GaussianMap map;
    std::vector<float> head;
  };
  const auto run = [&](int iterations, int every) {
    MappingConfig mc;
    mc.iterations = iterations;
    mc.prune_iterations = {0};
    mc.semantic_every = every;
    Result r{start, {}};
    SemanticTrainer trainer(tree, ts);
    slam::optimize_map(r.map, window, *raster, mc, 2.0, 7, 0, &trainer);
    r.head = trainer.head().parameters();
    return r;
  };
  const Result one = run(1, 1), two = run(2, 2), three = run(3, 2);
  const size_t N = one.map.size(), D = size_t(tree.dims());
  ASSERT_EQ(two.map.size(), N);
  const auto values = [](const float* p, size_t n) { return std::vector<float>(p, p + n); };
  // Iteration 1 of `two` has no semantic term: its embeddings are those of one iteration.
  EXPECT_EQ(values(two.map.semantics(), D * N), values(one.map.semantics(), D * N));
  EXPECT_EQ(two.head, one.head);
  EXPECT_NE(values(two.map.means(), 3 * N), values(one.map.means(), 3 * N)) << "colour and depth trained on";
  // Iteration 2 of `three` has it again.
  EXPECT_NE(values(three.map.semantics(), D * N), values(one.map.semantics(), D * N));
}
