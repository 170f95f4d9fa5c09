// A run loses nothing it computed: interrupts inside an iteration undo the unfinished frame and
// resume bit for bit; an unscorable evaluation frame is skipped and counted; a damaged
// checkpoint is refused before anything is overwritten; broken timing files are named.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include <hierslam/error.h>
#include <hierslam/interrupt.h>
#include <hierslam/map_io.h>
#include <hierslam/rasterizer.h>
#include <hierslam/run.h>
#include <hierslam/synth.h>

#include "test_support.h"

using namespace hierslam;
using namespace hierslam::testing;
namespace fs = std::filesystem;

namespace {

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

SlamConfig small_config() {
  SlamConfig c;
  c.tracking.iterations = 20;
  c.mapping.iterations = 10;
  c.mapping.first_frame_iterations = 40;
  c.mapping.map_every = 2;
  c.mapping.keyframe_every = 3;
  c.mapping.window = 4;
  c.checkpoint_every = 3;
  c.eval_every = 5;
  return c;
}

const fs::path& sequence() {
  static const fs::path root = [] {
    const fs::path dir = hierslam::testing::scratch_dir("robust-seq");
    SynthOptions o;
    o.frames = 6, o.width = 80, o.height = 60, o.seed = 11;
    write_synth_sequence(o, dir.string(), "room", false);
    return dir;
  }();
  return root;
}

std::unique_ptr<Dataset> open_room(const fs::path& root = sequence()) {
  return open_dataset("replica", root.string(), "room");
}

// The reference: the whole sequence without interruption.
const fs::path& full_run() {
  static const fs::path out = [] {
    RunOptions o;
    o.out_dir = hierslam::testing::scratch_dir("robust-full").string();
    run_slam(*open_room(), small_config(), o);
    return fs::path(o.out_dir);
  }();
  return out;
}

// Interrupts the run when `when` returns true after a frame, or before the first frame.
RunMetrics run_interrupted(const fs::path& out, const std::function<bool(size_t)>& when) {
  clear_interrupt();
  RunOptions o;
  o.out_dir = out.string();
  if (when(0)) request_interrupt();
  o.on_frame = [&](const FrameReport&, size_t done, size_t) {
    if (when(done)) request_interrupt();  // noticed inside the next frame's first iteration
  };
  const RunMetrics m = run_slam(*open_room(), small_config(), o);
  clear_interrupt();
  return m;
}

void expect_resume_matches_full_run(const fs::path& out) {
  RunOptions resume;
  resume.out_dir = out.string();
  resume.resume = true;
  const RunMetrics m = run_slam(*open_room(), small_config(), resume);
  ASSERT_FALSE(m.stopped);
  EXPECT_EQ(read_file(full_run() / "traj_est.txt"), read_file(out / "traj_est.txt"));
  EXPECT_EQ(read_file(full_run() / "map.ply"), read_file(out / "map.ply"));
}

// A rasterizer that counts its calls (forward and backward) and asks for an interrupt at call
// `interrupt_at` (0: never): a way to land an interrupt at a chosen point inside a mapping step.
class InterruptingRasterizer final : public Rasterizer {
 public:
  InterruptingRasterizer(long* calls, long interrupt_at)
      : inner_(make_rasterizer("cpu")), calls_(calls), at_(interrupt_at) {}
  std::string name() const override { return "interrupting cpu"; }
  RenderResult forward(const GaussianMap& map, const Camera& camera, const RasterSettings& s) override {
    tick();
    return inner_->forward(map, camera, s);
  }
  MapGradients backward(const GaussianMap& map, const Camera& camera, const RasterSettings& s,
                        const RenderResult& fwd, const RenderGradInput& grads) override {
    tick();
    return inner_->backward(map, camera, s, fwd, grads);
  }
  PoseJacobian pose_jacobian(const GaussianMap& map, const Camera& camera, const RasterSettings& s,
                             const RenderResult& fwd, int stride) override {
    return inner_->pose_jacobian(map, camera, s, fwd, stride);
  }

 private:
  void tick() {
    if (++*calls_ == at_) request_interrupt();
  }
  std::unique_ptr<Rasterizer> inner_;
  long* calls_;
  long at_;
};

}  // namespace

TEST(RunInterrupt, InsideTrackingKeepsTheCompletedFramesAndResumesBitForBit) {
  const fs::path out = hierslam::testing::scratch_dir("robust-int-track");
  const RunMetrics m = run_interrupted(out, [](size_t done) { return done == 5; });
  ASSERT_TRUE(m.stopped);
  EXPECT_EQ(m.frames_done, 5u) << "frame 5 was interrupted in its first iteration and undone";
  EXPECT_EQ(read_tum_trajectory((out / "traj_est.txt").string()).size(), 5u);
  expect_resume_matches_full_run(out);
}

TEST(RunInterrupt, InsideTheFirstMappingStepLeavesAnEmptyCheckpointThatResumes) {
  const fs::path out = hierslam::testing::scratch_dir("robust-int-first");
  const RunMetrics m = run_interrupted(out, [](size_t done) { return done == 0; });
  ASSERT_TRUE(m.stopped);
  EXPECT_EQ(m.frames_done, 0u);
  EXPECT_TRUE(fs::exists(out / "checkpoints" / "latest.bin"));
  expect_resume_matches_full_run(out);
}

// Frame 5 is a keyframe ((5 + 1) % 3 == 0) and maps ((5 + 1) % 2 == 0); the keyframe budget
// holds about one keyframe, so adding frame 5's spills older ones to the spill file first.
TEST(RunInterrupt, InsideAMappingStepProcessUndoesTheFrame) {
  SlamConfig config = small_config();
  config.mapping.keyframe_memory_mb = 0.05;  // 80x60 keyframes are 33.6 kB
  const auto dataset = open_room();
  // Count the rasterizer calls of frame 5's tracking and of its mapping step.
  long a_calls = 0;
  SlamSystem a(config, dataset->intrinsics(), std::make_unique<InterruptingRasterizer>(&a_calls, 0),
               dataset->size());
  for (size_t i = 0; i < 5; ++i) a.process(dataset->load(i));
  const long before_frame5 = a_calls;
  a.track(dataset->load(5));
  const long tracking_calls = a_calls - before_frame5;
  a.map_step();
  const long mapping_calls = a_calls - before_frame5 - tracking_calls;
  ASSERT_GT(mapping_calls, 4);

  // The same system, interrupted half way through frame 5's mapping step.
  clear_interrupt();
  long b_calls = 0;
  SlamSystem b(config, dataset->intrinsics(),
               std::make_unique<InterruptingRasterizer>(&b_calls, before_frame5 + tracking_calls + mapping_calls / 2),
               dataset->size());
  for (size_t i = 0; i < 5; ++i) b.process(dataset->load(i));
  const std::vector<float> means_before(b.map().means(), b.map().means() + 3 * b.map().size());
  const size_t keyframes_before = b.keyframe_count();
  EXPECT_THROW(b.process(dataset->load(5)), Interrupted);
  clear_interrupt();
  EXPECT_EQ(b.frames_processed(), 5u);
  ASSERT_GT(b.keyframe_spilled_bytes(), 0u) << "the budget made the store spill";
  EXPECT_EQ(b.keyframe_count(), keyframes_before);
  ASSERT_EQ(b.map().size() * 3, means_before.size());
  EXPECT_EQ(0, std::memcmp(b.map().means(), means_before.data(), means_before.size() * sizeof(float)))
      << "the map is that of frame 4 again";

  // Processing frame 5 again gives what the uninterrupted system gave (track + map_step is
  // process, tests/slam/test_run.cpp).
  b.process(dataset->load(5));
  ASSERT_EQ(a.map().size(), b.map().size());
  EXPECT_EQ(0, std::memcmp(a.map().means(), b.map().means(), 3 * a.map().size() * sizeof(float)));
  EXPECT_TRUE(a.trajectory().back() == b.trajectory().back());
}

TEST(RunEvaluation, AFrameWithoutValidDepthIsSkippedCountedAndOutputsWritten) {
  const fs::path root = hierslam::testing::scratch_dir("robust-no-depth-seq");
  fs::copy(sequence(), root, fs::copy_options::recursive);
  // Frame 4 is evaluated ((4 + 1) % 5 == 0): all its depth invalid.
  const fs::path depth = root / "room" / "results" / "depth000004.png";
  cv::Mat d = cv::imread(depth.string(), cv::IMREAD_UNCHANGED);
  d.setTo(0);
  cv::imwrite(depth.string(), d);

  RunOptions o;
  o.out_dir = hierslam::testing::scratch_dir("robust-no-depth").string();
  std::vector<std::string> log;
  o.on_message = [&](const std::string& m) { log.push_back(m); };
  const RunMetrics m = run_slam(*open_room(root), small_config(), o);
  EXPECT_EQ(m.values.at("eval_frames_skipped"), 1.0);
  EXPECT_EQ(m.values.at("eval_frames"), 1.0);  // frame 0
  bool named = false;
  for (const auto& l : log) named |= contains(l, "frame 4 skipped: the frame has no valid depth");
  EXPECT_TRUE(named);
  for (const char* f : {"metrics.json", "map.ply", "traj_gt.txt", "traj_est.txt", "trajectory.png"})
    EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / f)) << f;
  EXPECT_TRUE(contains(read_file(fs::path(o.out_dir) / "metrics.json"), "\"eval_frames_skipped\": 1.0"));
}

TEST(RunCheckpoint, FlippedBytesAreRefusedAndNothingIsOverwritten) {
  const fs::path out = hierslam::testing::scratch_dir("robust-corrupt");
  fs::copy(full_run(), out, fs::copy_options::recursive);
  const fs::path ckpt = out / "checkpoints" / "latest.bin";
  std::string bytes = read_file(ckpt);
  ASSERT_GT(bytes.size(), 20000u);
  for (size_t k = 0; k < 100; ++k) bytes[10000 + 97 * k % (bytes.size() - 10016)] ^= 0x5a;
  write_file(ckpt, bytes);
  const std::string traj = read_file(out / "traj_est.txt"), metrics = read_file(out / "metrics.json");

  RunOptions resume;
  resume.out_dir = out.string();
  resume.resume = true;
  const std::string msg = error_of([&] { run_slam(*open_room(), small_config(), resume); });
  EXPECT_TRUE(contains(msg, ckpt.string())) << msg;
  EXPECT_TRUE(contains(msg, "checksum")) << msg;
  EXPECT_EQ(read_file(out / "traj_est.txt"), traj);
  EXPECT_EQ(read_file(out / "metrics.json"), metrics);

  // Cut short, and one flipped byte in the last field: refused too.
  write_file(ckpt, read_file(full_run() / "checkpoints" / "latest.bin").substr(0, 5000));
  EXPECT_TRUE(contains(error_of([&] { run_slam(*open_room(), small_config(), resume); }), "corrupt checkpoint"));
  std::string one = read_file(full_run() / "checkpoints" / "latest.bin");
  one[one.size() - 20] ^= 1;
  write_file(ckpt, one);
  EXPECT_TRUE(contains(error_of([&] { run_slam(*open_room(), small_config(), resume); }), "checksum"));
}

TEST(RunCheckpoint, BrokenOrMissingTimingsFileIsNamed) {
  const fs::path out = hierslam::testing::scratch_dir("robust-timings");
  const RunMetrics m = run_interrupted(out, [](size_t done) { return done == 4; });
  ASSERT_TRUE(m.stopped);
  const fs::path totals = out / "checkpoints" / "latest.json";
  write_file(totals, "{\"tracking_seconds\": 1.0,");
  RunOptions resume;
  resume.out_dir = out.string();
  resume.resume = true;
  const std::string msg = error_of([&] { run_slam(*open_room(), small_config(), resume); });
  EXPECT_TRUE(contains(msg, totals.string())) << msg;
  EXPECT_TRUE(contains(msg, "not valid JSON")) << msg;

  fs::remove(totals);
  std::vector<std::string> log;
  resume.on_message = [&](const std::string& l) { log.push_back(l); };
  EXPECT_FALSE(run_slam(*open_room(), small_config(), resume).stopped);
  bool said = false;
  for (const auto& l : log) said |= contains(l, "latest.json is missing");
  EXPECT_TRUE(said);
}

TEST(RunSemantics, LabelIdsOutsideTheTreeAreSaidOnce) {
  const fs::path root = hierslam::testing::scratch_dir("robust-unknown-labels-seq");
  fs::copy(sequence(), root, fs::copy_options::recursive);
  const fs::path labels = root / "room" / "semantic_class" / "semantic_class_0.png";
  cv::Mat l = cv::imread(labels.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(l.empty());
  l(cv::Rect(0, 0, 10, 10)).setTo(9999);  // no class of Replica's tree
  cv::imwrite(labels.string(), l);

  DatasetOptions opts;
  opts.max_frames = 1;
  const auto dataset = open_dataset("replica", root.string(), "room", opts);
  SlamConfig config = small_config();
  config.mapping.first_frame_iterations = 3;
  RunOptions o;
  o.out_dir = hierslam::testing::scratch_dir("robust-unknown-labels").string();
  o.semantic_mode = "hier";
  o.tree_path = std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json";
  std::vector<std::string> log;
  o.on_message = [&](const std::string& m) { log.push_back(m); };
  run_slam(*dataset, config, o);
  size_t said = 0;
  for (const auto& m : log) said += contains(m, "label ids 9999 are not classes of the tree");
  EXPECT_EQ(said, 1u);
}
