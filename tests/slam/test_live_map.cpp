// RunOptions::live_map (hierslam_run --live-map): map_live.ply after every mapping step, written
// atomically, naming its frame; removed once the finished run has written map.ply.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/map_io.h>
#include <hierslam/run.h>
#include <hierslam/synth.h>

#include "test_support.h"

using namespace hierslam;
using namespace hierslam::testing;
namespace fs = std::filesystem;

namespace {

GaussianMap small_map(size_t n, int semantic_dims = 0) {
  GaussianMap m(semantic_dims);
  for (size_t i = 0; i < n; ++i) {
    const float s = float(i);
    const float mean[3] = {s, 2 * s, 1.0f}, color[3] = {0.5f, 0.25f, 0.75f};
    std::vector<float> sem(size_t(semantic_dims), 0.1f * s);
    m.add(mean, -2.0f, color, 0.0f, semantic_dims ? sem.data() : nullptr);
  }
  return m;
}

// The header lines of a PLY file, up to end_header.
std::string ply_header(const fs::path& path) {
  const std::string bytes = read_file(path);
  return bytes.substr(0, bytes.find("end_header"));
}

const fs::path& tiny_sequence() {
  static const fs::path root = [] {
    const fs::path dir = scratch_dir("live-map-seq");
    SynthOptions o;
    o.frames = 4, o.width = 160, o.height = 90, o.seed = 3;
    write_synth_sequence(o, dir.string(), "room", false);
    return dir;
  }();
  return root;
}

SlamConfig tiny_config() {
  SlamConfig c;
  c.tracking.iterations = 5;
  c.mapping.iterations = 5;
  c.mapping.first_frame_iterations = 10;
  c.mapping.map_every = 2;
  c.checkpoint_every = 0;
  return c;
}

}  // namespace

TEST(MapPly, AtomicSaveReplacesTheFileWholeAndKeepsTheComment) {
  const fs::path dir = scratch_dir("live-map-atomic");
  const fs::path path = dir / "map_live.ply";
  save_map_ply_atomically(path.string(), small_map(5, 3), "frame 7");
  EXPECT_TRUE(contains(ply_header(path), "comment hierslam map\ncomment frame 7\n")) << ply_header(path);
  GaussianMap loaded = load_map_ply(path.string());
  EXPECT_EQ(loaded.size(), 5u);
  EXPECT_EQ(loaded.semantic_dims(), 3);

  save_map_ply_atomically(path.string(), small_map(9), "frame 8");
  loaded = load_map_ply(path.string());
  EXPECT_EQ(loaded.size(), 9u);
  EXPECT_TRUE(contains(ply_header(path), "comment frame 8\n"));
  EXPECT_FALSE(fs::exists(dir / "map_live.ply.tmp")) << "the temporary file is renamed, not left";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"map_live.ply"});

  // Without a comment the header is the one save_map_ply always wrote.
  save_map_ply((dir / "plain.ply").string(), small_map(2));
  EXPECT_FALSE(contains(ply_header(dir / "plain.ply"), "comment frame"));
  EXPECT_TRUE(contains(error_of([&] { save_map_ply_atomically(path.string(), small_map(1), "two\nlines"); }),
                       "one line"));
  EXPECT_EQ(load_map_ply(path.string()).size(), 9u) << "a refused write leaves the previous snapshot";
  EXPECT_TRUE(contains(error_of([&] { save_map_ply_atomically((dir / "no" / "such" / "m.ply").string(), small_map(1)); }),
                       "m.ply.tmp"));
}

TEST(SlamRun, LiveMapIsTheMapAfterEveryMappingStep) {
  const auto dataset = open_dataset("replica", tiny_sequence().string(), "room");
  RunOptions options;
  options.out_dir = scratch_dir("live-map-run").string();
  options.live_map = true;
  const fs::path live = fs::path(options.out_dir) / "map_live.ply";
  std::vector<int> snapshots;
  fs::file_time_type last_write{};
  options.on_step = [&](const SlamSystem& slam, const Frame&, const FrameReport& r) {
    ASSERT_TRUE(fs::exists(live)) << "frame " << r.index;
    const fs::file_time_type written = fs::last_write_time(live);
    if (!r.mapped) {
      EXPECT_EQ(written, last_write) << "frame " << r.index << " did not map: the snapshot stays";
      return;
    }
    last_write = written;
    const GaussianMap snapshot = load_map_ply(live.string());
    EXPECT_EQ(snapshot.size(), slam.map().size()) << "frame " << r.index;
    const std::vector<float> a(snapshot.means(), snapshot.means() + 3 * snapshot.size()),
        b(slam.map().means(), slam.map().means() + 3 * slam.map().size());
    EXPECT_EQ(a, b) << "frame " << r.index;
    EXPECT_TRUE(contains(ply_header(live), "comment frame " + std::to_string(r.index) + "\n"));
    snapshots.push_back(r.index);
  };
  const RunMetrics m = run_slam(*dataset, tiny_config(), options);
  ASSERT_FALSE(m.stopped);
  EXPECT_EQ(snapshots, (std::vector<int>{0, 1, 3}));  // frame 0, and (t + 1) % map_every == 0
  EXPECT_FALSE(fs::exists(live)) << "a finished run has map.ply instead";
  EXPECT_TRUE(fs::exists(fs::path(options.out_dir) / "map.ply"));

  // Without the option no snapshot is written.
  RunOptions plain;
  plain.out_dir = scratch_dir("live-map-off").string();
  bool seen = false;
  plain.on_step = [&](const SlamSystem&, const Frame&, const FrameReport&) {
    seen = seen || fs::exists(fs::path(plain.out_dir) / "map_live.ply");
  };
  run_slam(*dataset, tiny_config(), plain);
  EXPECT_FALSE(seen);
}

TEST(SlamRun, AStoppedLiveRunLeavesItsLastSnapshot) {
  const auto dataset = open_dataset("replica", tiny_sequence().string(), "room");
  RunOptions options;
  options.out_dir = scratch_dir("live-map-stopped").string();
  options.live_map = true;
  size_t frames = 0, map_size = 0;
  int last_mapped = -1;
  options.on_step = [&](const SlamSystem& slam, const Frame&, const FrameReport& r) {
    ++frames;
    map_size = slam.map().size();
    if (r.mapped) last_mapped = r.index;
  };
  options.should_stop = [&] { return frames == 3; };  // after frames 0 (mapped), 1 (mapped), 2
  const RunMetrics m = run_slam(*dataset, tiny_config(), options);
  ASSERT_TRUE(m.stopped);
  const fs::path live = fs::path(options.out_dir) / "map_live.ply";
  ASSERT_TRUE(fs::exists(live));
  EXPECT_EQ(load_map_ply(live.string()).size(), map_size);
  EXPECT_EQ(last_mapped, 1);
  EXPECT_TRUE(contains(ply_header(live), "comment frame 1\n"));
}
