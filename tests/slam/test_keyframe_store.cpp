// The keyframe memory budget (mapping.keyframe_memory_mb): the store spills oldest first and
// reads back exactly what it wrote; a damaged spill file is an error naming it; a SLAM run that
// spills gives the same trajectory and map, bit for bit, as one that keeps every keyframe in
// memory, also across a checkpoint; and the config key is validated.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <hierslam/error.h>
#include <hierslam/slam.h>
#include <hierslam/synth.h>

#include "slam/mapping/keyframe_store.h"
#include "test_support.h"

using namespace hierslam;
using slam::Keyframe;
using slam::KeyframeStore;
namespace fs = std::filesystem;

namespace {

// A W x H keyframe whose pixels depend on `index` (labels too when `labels`).
Keyframe make_keyframe(int index, int W, int H, bool labels) {
  Keyframe k;
  k.index = index;
  k.world_to_camera(0, 3) = 0.1 * index;
  k.intrinsics = Intrinsics{50.0, 50.0, W / 2.0, H / 2.0, W, H};
  const size_t px = size_t(W) * H;
  k.color.resize(3 * px);
  k.depth.resize(px);
  for (size_t i = 0; i < 3 * px; ++i) k.color[i] = uint8_t((i * 7 + size_t(index) * 13) & 255);
  for (size_t i = 0; i < px; ++i) k.depth[i] = 0.5f + 0.001f * float(i) + float(index);
  if (labels) {
    k.labels.resize(px);
    for (size_t i = 0; i < px; ++i) k.labels[i] = int32_t((i + size_t(index)) % 11);
  }
  return k;
}

bool same_pixels(const Keyframe& a, const Keyframe& b) {
  return a.index == b.index && a.color == b.color && a.depth == b.depth && a.labels == b.labels &&
         a.world_to_camera == b.world_to_camera && a.intrinsics.width == b.intrinsics.width;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no hierslam::Error thrown";
  return "";
}

}  // namespace

TEST(KeyframeStore, SpillsOldestFirstWithinTheBudgetAndReadsBackExactly) {
  const fs::path dir = hierslam::testing::scratch_dir("kf-store");
  const size_t one = make_keyframe(0, 20, 10, true).bytes();
  KeyframeStore store(size_t(2.5 * double(one)), (dir / "keyframes.bin").string());
  std::vector<Keyframe> added;
  for (int i = 0; i < 6; ++i) {
    added.push_back(make_keyframe(i, 20, 10, true));
    store.add(added.back());
    EXPECT_LE(store.memory_bytes(), store.budget_bytes()) << "after keyframe " << i;
  }
  EXPECT_FALSE(fs::exists(dir / "keyframes.bin.loading"));
  ASSERT_TRUE(fs::exists(dir / "keyframes.bin"));
  // Two fit: the four oldest are spilled, the two newest are in memory.
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(store.spilled(i), i < 4) << i;
  size_t spilled = 0;
  for (size_t i = 0; i < 4; ++i) spilled += added[i].bytes();
  EXPECT_EQ(store.spilled_bytes(), spilled);
  EXPECT_EQ(store.memory_bytes(), added[4].bytes() + added[5].bytes());
  for (size_t i = 0; i < 6; ++i) EXPECT_TRUE(same_pixels(*store.get(i), added[i])) << "keyframe " << i;
  const auto poses = store.poses(3);
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[2].world_to_camera, added[2].world_to_camera);

  // A keyframe larger than the whole budget goes straight to the file.
  KeyframeStore tiny(1, "");
  tiny.add(make_keyframe(7, 20, 10, false));
  EXPECT_EQ(tiny.memory_bytes(), 0u);
  EXPECT_TRUE(same_pixels(*tiny.get(0), make_keyframe(7, 20, 10, false)));

  // No budget: nothing spills, no file.
  KeyframeStore unbounded(0, (dir / "none.bin").string());
  for (int i = 0; i < 4; ++i) unbounded.add(make_keyframe(i, 20, 10, false));
  EXPECT_EQ(unbounded.spilled_bytes(), 0u);
  EXPECT_FALSE(fs::exists(dir / "none.bin"));
}

TEST(KeyframeStore, TheSpillFileGoesWithTheStore) {
  const fs::path dir = hierslam::testing::scratch_dir("kf-store-scratch");
  {
    KeyframeStore store(1, (dir / "keyframes.bin").string());
    store.add(make_keyframe(0, 8, 8, false));
    EXPECT_TRUE(fs::exists(dir / "keyframes.bin"));
    EXPECT_THROW(store.set_spill_path((dir / "other.bin").string()), Error);
  }
  EXPECT_FALSE(fs::exists(dir / "keyframes.bin")) << "the spill file is scratch, removed with its store";
}

TEST(KeyframeStore, ADamagedSpillFileIsAnErrorNamingIt) {
  const fs::path dir = hierslam::testing::scratch_dir("kf-store-corrupt");
  const fs::path file = dir / "keyframes.bin";
  KeyframeStore store(1, file.string());  // everything spills
  for (int i = 0; i < 3; ++i) store.add(make_keyframe(i, 16, 12, false));
  ASSERT_TRUE(store.spilled(2));
  const auto record = fs::file_size(file) / 3;

  // Flip the bits of a byte in the middle record's payload: its checksum fails.
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(std::streamoff(record + record / 2));
    const char c = char(f.get());
    f.seekp(std::streamoff(record + record / 2));
    f.put(char(~c));
  }
  std::string m = message_of([&] { store.get(1); });
  EXPECT_NE(m.find(file.string()), std::string::npos) << m;
  EXPECT_NE(m.find("corrupt"), std::string::npos) << m;
  EXPECT_NE(m.find("keyframe 1"), std::string::npos) << m;
  EXPECT_TRUE(same_pixels(*store.get(0), make_keyframe(0, 16, 12, false))) << "other records are intact";

  // Cut the file short: the last record ends early.
  fs::resize_file(file, 2 * record + 10);
  m = message_of([&] { store.get(2); });
  EXPECT_NE(m.find(file.string()), std::string::npos) << m;
  EXPECT_NE(m.find("cut short"), std::string::npos) << m;

  // A spill file that cannot be created is named too.
  KeyframeStore nowhere(1, (dir / "missing-folder" / "keyframes.bin").string());
  m = message_of([&] { nowhere.add(make_keyframe(0, 8, 8, false)); });
  EXPECT_NE(m.find((dir / "missing-folder" / "keyframes.bin").string()), std::string::npos) << m;
  EXPECT_NE(m.find("cannot create"), std::string::npos) << m;
}

namespace {

SlamConfig spill_test_config(double budget_mb) {
  SlamConfig c;
  c.tracking.iterations = 12;
  c.mapping.iterations = 8;
  c.mapping.first_frame_iterations = 40;
  c.mapping.map_every = 2;
  c.mapping.keyframe_every = 2;
  c.mapping.window = 4;
  c.mapping.overlap_border = 4;
  c.mapping.keyframe_memory_mb = budget_mb;
  return c;
}

struct RunResult {
  std::vector<Mat4> trajectory;
  std::vector<float> means, colors, opacity, radii;
  size_t max_keyframe_bytes = 0, spilled_bytes = 0, keyframes = 0;
};

void copy_out(const SlamSystem& s, RunResult& r) {
  const GaussianMap& m = s.map();
  r.trajectory = s.trajectory();
  r.means.assign(m.means(), m.means() + 3 * m.size());
  r.colors.assign(m.colors(), m.colors() + 3 * m.size());
  r.opacity.assign(m.opacity_logits(), m.opacity_logits() + m.size());
  r.radii.assign(m.log_radii(), m.log_radii() + m.size());
  r.spilled_bytes = s.keyframe_spilled_bytes();
  r.keyframes = s.keyframe_count();
}

void expect_same(const RunResult& a, const RunResult& b, const char* what) {
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size()) << what;
  for (size_t i = 0; i < a.trajectory.size(); ++i)
    EXPECT_EQ(0, std::memcmp(a.trajectory[i].data(), b.trajectory[i].data(), sizeof(double) * 16))
        << what << ": frame " << i;
  EXPECT_EQ(a.means, b.means) << what;
  EXPECT_EQ(a.colors, b.colors) << what;
  EXPECT_EQ(a.opacity, b.opacity) << what;
  EXPECT_EQ(a.radii, b.radii) << what;
}

}  // namespace

TEST(KeyframeMemory, SpillingGivesTheSameRunBitForBitAndKeepsTheBudget) {
  SynthOptions o;
  o.width = 64, o.height = 48, o.frames = 10, o.seed = 3;
  const SynthScene scene(o);
  const fs::path dir = hierslam::testing::scratch_dir("kf-memory-run");
  const size_t keyframe_bytes = size_t(64 * 48 * 7);
  // Room for two keyframes' pixels: of the seven keyframes (frames 0, 1, 3, 5, 7, 8, 9), five
  // are spilled.
  const double budget_mb = 2.5 * double(keyframe_bytes) / (1024.0 * 1024.0);
  const size_t budget_bytes = size_t(budget_mb * 1024 * 1024);

  // A run over frames [0, frames), or from the checkpoint `ckpt` when `resume`; without
  // `resume`, a non-empty `ckpt` is written at the end.
  const auto run = [&](double mb, const std::string& spill, size_t frames, bool resume, const std::string& ckpt) {
    RunResult r;
    SlamSystem s(spill_test_config(mb), scene.frame(0).intrinsics, make_cpu_rasterizer(), size_t(o.frames));
    if (!spill.empty()) s.set_keyframe_spill_file(spill);
    size_t start = 0;
    if (resume) {
      s.load_checkpoint(ckpt);
      start = s.frames_processed();
    }
    for (size_t i = start; i < frames; ++i) {
      s.process(scene.frame(int(i)));
      r.max_keyframe_bytes = std::max(r.max_keyframe_bytes, s.keyframe_bytes());
    }
    if (!ckpt.empty() && !resume) s.save_checkpoint(ckpt);
    copy_out(s, r);
    return r;
  };
  const RunResult unbounded = run(0, "", size_t(o.frames), false, "");
  EXPECT_EQ(unbounded.spilled_bytes, 0u);
  const RunResult spilled = run(budget_mb, (dir / "keyframes.bin").string(), size_t(o.frames), false, "");
  EXPECT_EQ(spilled.spilled_bytes, (spilled.keyframes - 2) * keyframe_bytes);
  EXPECT_LE(spilled.max_keyframe_bytes, budget_bytes);
  EXPECT_GT(unbounded.max_keyframe_bytes, budget_bytes);
  expect_same(unbounded, spilled, "spilled vs in memory");
  EXPECT_FALSE(fs::exists(dir / "keyframes.bin")) << "the spill file is removed with the system";
  // Without a spill file set, spilling goes to an anonymous temporary file.
  expect_same(unbounded, run(budget_mb, "", size_t(o.frames), false, ""), "spilled to a temporary file");

  // A checkpoint holds the spilled keyframes too: stop after 7 frames, resume, same result.
  const std::string ckpt = (dir / "ckpt.bin").string();
  run(budget_mb, (dir / "keyframes.bin").string(), 7, false, ckpt);
  const RunResult resumed = run(budget_mb, (dir / "keyframes.bin").string(), size_t(o.frames), true, ckpt);
  EXPECT_LE(resumed.max_keyframe_bytes, budget_bytes);
  expect_same(unbounded, resumed, "resumed from a checkpoint with spilled keyframes");
  EXPECT_FALSE(fs::exists(dir / "keyframes.bin.loading"));
}

TEST(KeyframeMemory, TheBudgetKeyIsValidated) {
  const fs::path dir = hierslam::testing::scratch_dir("kf-memory-config");
  const auto write = [&](const std::string& text) {
    const fs::path p = dir / "c.json";
    std::ofstream(p) << text;
    return p.string();
  };
  EXPECT_EQ(load_slam_config(write(R"({"mapping": {"keyframe_memory_mb": 0.25}})")).mapping.keyframe_memory_mb, 0.25);
  EXPECT_EQ(load_slam_config(write(R"({"mapping": {"keyframe_memory_mb": 0}})")).mapping.keyframe_memory_mb, 0.0);
  EXPECT_EQ(SlamConfig().mapping.keyframe_memory_mb, 512.0);
  for (const char* bad : {R"({"mapping": {"keyframe_memory_mb": -1}})", R"({"mapping": {"keyframe_memory_mb": "big"}})"}) {
    const std::string path = write(bad);
    const std::string m = message_of([&] { load_slam_config(path); });
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find("mapping.keyframe_memory_mb"), std::string::npos) << m;
  }
}
