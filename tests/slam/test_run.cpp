// A short generated sequence end to end: ATE, outputs, resume bit for bit, bad configs.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <hierslam/error.h>
#include <hierslam/map_init.h>
#include <hierslam/map_io.h>
#include <hierslam/run.h>
#include <hierslam/synth.h>

#include "test_support.h"

using namespace hierslam;
using namespace hierslam::testing;
namespace fs = std::filesystem;

namespace {

// A cheap config for tests: fewer iterations than the reference, same machinery.
SlamConfig test_config() {
  SlamConfig c;
  c.tracking.iterations = 30;
  c.mapping.iterations = 15;
  c.mapping.first_frame_iterations = 100;
  c.mapping.map_every = 2;
  c.mapping.keyframe_every = 3;
  c.mapping.window = 5;
  c.checkpoint_every = 4;
  return c;
}

const fs::path& sequence_root() {
  static const fs::path root = [] {
    const fs::path dir = hierslam::testing::scratch_dir("slam-run-seq");
    SynthOptions o;
    o.frames = 12, o.width = 176, o.height = 132, o.seed = 5;
    write_synth_sequence(o, dir.string(), "room", false);
    return dir;
  }();
  return root;
}

// frames.jsonl's lines as "frame: pose" (the frame number and the world_to_camera numbers).
std::vector<std::string> frame_poses(const fs::path& path) {
  std::vector<std::string> out;
  std::istringstream in(read_file(path));
  for (std::string line; std::getline(in, line);) {
    const size_t frame = line.find("\"frame\":"), pose = line.find("\"world_to_camera\":[");
    if (frame == std::string::npos || pose == std::string::npos) {
      out.push_back("bad line: " + line);
      continue;
    }
    out.push_back(line.substr(frame, line.find(',', frame) - frame) + " " +
                  line.substr(pose, line.find(']', pose) - pose));
  }
  return out;
}

}  // namespace

TEST(SlamRun, ShortSequenceEndToEndWithResume) {
  const auto dataset = open_dataset("replica", sequence_root().string(), "room");
  const SlamConfig config = test_config();

  RunOptions full;
  full.out_dir = hierslam::testing::scratch_dir("slam-run-full").string();
  const RunMetrics m = run_slam(*dataset, config, full);
  ASSERT_FALSE(m.stopped);
  EXPECT_LT(m.values.at("ate_rmse_cm"), 1.0);
  EXPECT_GT(m.values.at("psnr_db"), 20.0);
  EXPECT_LT(m.values.at("depth_l1_cm"), 3.0);
  EXPECT_EQ(m.values.at("frames"), 12.0);
  for (const char* f : {"traj_est.txt", "traj_gt.txt", "metrics.json", "map.ply", "trajectory.png",
                        "config.json", "renders/frame000000.png", "renders/frame000004.png",
                        "checkpoints/latest.bin"})
    EXPECT_TRUE(fs::exists(fs::path(full.out_dir) / f)) << f;
  const GaussianMap loaded = load_map_ply((fs::path(full.out_dir) / "map.ply").string());
  EXPECT_EQ(double(loaded.size()), m.values.at("num_gaussians"));

  EXPECT_EQ(m.values.at("keyframe_spilled_bytes"), 0.0) << "the default budget holds these keyframes";

  // Stop after 6 frames (a checkpoint was written at 4 and at the stop), then resume, with a
  // keyframe budget of about two keyframes (176 x 132 x 7 bytes each), so that keyframes are
  // spilled and the checkpoints hold spilled ones: the same result as the run in memory.
  SlamConfig spilling = config;
  spilling.mapping.keyframe_memory_mb = 0.35;
  RunOptions part;
  part.out_dir = hierslam::testing::scratch_dir("slam-run-resumed").string();
  size_t seen = 0;
  part.on_frame = [&](const FrameReport&, size_t done, size_t) { seen = done; };
  part.should_stop = [&] { return seen >= 6; };
  const RunMetrics stopped = run_slam(*dataset, spilling, part);
  ASSERT_TRUE(stopped.stopped);
  EXPECT_EQ(stopped.frames_done, 6u);
  RunOptions resume;
  resume.out_dir = part.out_dir;
  resume.resume = true;
  const RunMetrics resumed = run_slam(*dataset, spilling, resume);
  ASSERT_FALSE(resumed.stopped);
  EXPECT_GT(resumed.values.at("keyframe_spilled_bytes"), 0.0);
  EXPECT_LE(resumed.values.at("keyframe_bytes"), 0.35 * 1024 * 1024);
  EXPECT_NE(read_file(fs::path(part.out_dir) / "metrics.json").find("keyframe_spilled_bytes"), std::string::npos);
  EXPECT_FALSE(fs::exists(fs::path(part.out_dir) / "keyframes.bin")) << "the spill file is scratch";
  EXPECT_EQ(read_file(fs::path(full.out_dir) / "traj_est.txt"),
            read_file(fs::path(part.out_dir) / "traj_est.txt"))
      << "a resumed run must give the same trajectory, bit for bit";
  EXPECT_EQ(read_file(fs::path(full.out_dir) / "map.ply"), read_file(fs::path(part.out_dir) / "map.ply"));
  // frames.jsonl: a line per frame, in order across the stop and the resume, with the poses of
  // the uninterrupted run (the timings differ).
  const std::vector<std::string> full_frames = frame_poses(fs::path(full.out_dir) / "frames.jsonl");
  EXPECT_EQ(full_frames.size(), 12u);
  EXPECT_EQ(full_frames, frame_poses(fs::path(part.out_dir) / "frames.jsonl"));
  EXPECT_TRUE(fs::exists(fs::path(full.out_dir) / "camera.json"));

  // A checkpoint of another config is refused.
  SlamConfig other = spilling;
  other.mapping.iterations = 16;
  EXPECT_THROW(run_slam(*dataset, other, resume), Error);
}

TEST(SlamConfigFile, UnknownKeysAndBadValuesNameTheKey) {
  const fs::path dir = hierslam::testing::scratch_dir("slam-config");
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const auto message = [](const std::string& path) {
    try {
      load_slam_config(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(write("a.json", R"({"tracking": {"iteratoins": 40}})")).find("tracking.iteratoins"), std::string::npos);
  EXPECT_NE(message(write("b.json", R"({"trackin": {}})")).find("unknown section 'trackin'"), std::string::npos);
  EXPECT_NE(message(write("c.json", R"({"mapping": {"iterations": "many"}})")).find("mapping.iterations"), std::string::npos);
  EXPECT_NE(message(write("d.json", R"({"tracking": {"optimizer": "sgd"}})")).find("adam, ceres"), std::string::npos);
  EXPECT_NE(message(write("e.json", R"({"tracking": )")).find("not valid JSON"), std::string::npos);
  EXPECT_NE(message((dir / "missing.json").string()).find("cannot open"), std::string::npos);
  EXPECT_NE(message(write("g.json", R"({"mapping": {"semantic_every": 0}})")).find("mapping.semantic_every"),
            std::string::npos);
  EXPECT_NE(message(write("h.json", R"({"mapping": {"semantic_init": "label"}})")).find("random, labels"),
            std::string::npos);
  const SlamConfig ok = load_slam_config(write(
      "f.json", R"({"mapping": {"iterations": 7, "semantic_every": 3, "semantic_init": "labels"}, "run": {"seed": 3}})"));
  EXPECT_EQ(ok.mapping.iterations, 7);
  EXPECT_EQ(ok.mapping.semantic_every, 3);
  EXPECT_EQ(ok.mapping.semantic_init, "labels");
  EXPECT_EQ(ok.seed, 3u);
  EXPECT_EQ(ok.tracking.iterations, 40);  // default kept
  // Every shipped SLAM config loads (configs/*.json; configs/suites/ holds hierslam-suite's files,
  // which its own tests check).
  int shipped = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(HIERSLAM_SOURCE_DIR) / "configs")) {
    if (!entry.is_regular_file() || entry.path().extension() != ".json") continue;
    EXPECT_NO_THROW(load_slam_config(entry.path().string())) << entry.path();
    ++shipped;
  }
  EXPECT_GE(shipped, 6);
}

TEST(SlamRun, RejectsFramesOutOfOrderAndWrongSize) {
  const auto dataset = open_dataset("replica", sequence_root().string(), "room");
  SlamSystem slam(test_config(), dataset->intrinsics(), make_cpu_rasterizer(), dataset->size());
  EXPECT_THROW(slam.process(dataset->load(1)), Error);
  Frame f = dataset->load(0);
  f.intrinsics = f.intrinsics.scaled(0.5);
  EXPECT_THROW(slam.process(f), Error);
}

TEST(SlamRun, TrackAndMapStepsEqualProcess) {
  DatasetOptions opts;
  opts.max_frames = 5;
  const auto dataset = open_dataset("replica", sequence_root().string(), "room", opts);
  SlamConfig config = test_config();
  config.mapping.first_frame_iterations = 30;
  SlamSystem whole(config, dataset->intrinsics(), make_cpu_rasterizer(), dataset->size());
  SlamSystem split(config, dataset->intrinsics(), make_cpu_rasterizer(), dataset->size());
  EXPECT_THROW(split.map_step(), Error);  // nothing tracked yet
  for (size_t i = 0; i < dataset->size(); ++i) {
    const Frame f = dataset->load(i);
    const FrameReport a = whole.process(f);
    const FrameReport b = split.track(f);
    EXPECT_FALSE(b.mapped);
    EXPECT_EQ(a.keyframe, b.keyframe) << "frame " << i;
    EXPECT_EQ(a.mapped, split.mapping_due(int(i)));
    if (split.mapping_due(int(i))) {
      const FrameReport m = split.map_step();
      EXPECT_TRUE(m.mapped);
      EXPECT_EQ(m.mapping_iterations, a.mapping_iterations);
      EXPECT_EQ(m.gaussians_added, a.gaussians_added);
    }
    ASSERT_EQ(whole.map().size(), split.map().size()) << "frame " << i;
    EXPECT_EQ(whole.trajectory().back(), split.trajectory().back()) << "frame " << i;
  }
  EXPECT_EQ(0, std::memcmp(whole.map().means(), split.map().means(), whole.map().size() * 3 * sizeof(float)));
  EXPECT_EQ(whole.keyframe_count(), split.keyframe_count());

  // An extra mapping step on demand changes the map; after a checkpoint restore there is no
  // frame to map until the next one is tracked.
  const std::vector<float> before(split.map().colors(), split.map().colors() + 3 * split.map().size());
  EXPECT_TRUE(split.map_step().mapped);
  EXPECT_NE(0, std::memcmp(before.data(), split.map().colors(), before.size() * sizeof(float)));
  const fs::path ckpt = hierslam::testing::scratch_dir("slam-split-ckpt") / "c.bin";
  whole.save_checkpoint(ckpt.string());
  SlamSystem restored(config, dataset->intrinsics(), make_cpu_rasterizer(), dataset->size());
  restored.load_checkpoint(ckpt.string());
  try {
    restored.map_step();
    ADD_FAILURE() << "map_step() after load_checkpoint did not throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint"), std::string::npos) << e.what();
  }
}

TEST(SlamRun, HierarchicalSemanticsLearnAndResume) {
  // The generated sequence carries Replica's class list, as data/trees/replica.json.
  DatasetOptions opts;
  opts.max_frames = 8;
  const auto dataset = open_dataset("replica", sequence_root().string(), "room", opts);
  ASSERT_TRUE(dataset->has_labels());
  SlamConfig config = test_config();
  RunOptions full;
  full.out_dir = hierslam::testing::scratch_dir("slam-sem-full").string();
  full.semantic_mode = "hier";
  full.tree_path = std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json";
  const RunMetrics m = run_slam(*dataset, config, full);
  ASSERT_EQ(m.miou_levels_pct.size(), 6u);
  EXPECT_GT(m.values.at("miou_pct"), 80.0);
  for (size_t l = 0; l < m.miou_levels_pct.size(); ++l)
    EXPECT_GT(m.miou_levels_pct[l], 40.0) << "level " << l;
  EXPECT_GT(m.values.at("semantic_bytes"), 0.0);
  for (const char* f : {"semantic_head.json", "renders/frame000000_semantic.png", "renders/frame000000_semantic_ids.png"})
    EXPECT_TRUE(fs::exists(fs::path(full.out_dir) / f)) << f;
  EXPECT_EQ(load_map_ply((fs::path(full.out_dir) / "map.ply").string()).semantic_dims(), 27);

  // F and its optimizer state travel in the checkpoint: resume stays bit for bit.
  RunOptions part = full;
  part.out_dir = hierslam::testing::scratch_dir("slam-sem-part").string();
  size_t seen = 0;
  part.on_frame = [&](const FrameReport&, size_t done, size_t) { seen = done; };
  part.should_stop = [&] { return seen >= 5; };
  ASSERT_TRUE(run_slam(*dataset, config, part).stopped);
  RunOptions resume = full;
  resume.out_dir = part.out_dir;
  resume.resume = true;
  run_slam(*dataset, config, resume);
  EXPECT_EQ(read_file(fs::path(full.out_dir) / "semantic_head.json"),
            read_file(fs::path(part.out_dir) / "semantic_head.json"));
  EXPECT_EQ(read_file(fs::path(full.out_dir) / "map.ply"), read_file(fs::path(part.out_dir) / "map.ply"));
}

// mapping.semantic_pixels from a run's config to the semantic term: a quarter of the pixels
// train F and the embeddings to another result than every pixel does, and still learn.
TEST(SlamRun, SemanticsOnSampledPixelsLearn) {
  DatasetOptions opts;
  opts.max_frames = 2;
  const auto dataset = open_dataset("replica", sequence_root().string(), "room", opts);
  SlamConfig config = test_config();
  const Intrinsics k = dataset->intrinsics();
  RunOptions every;
  every.out_dir = hierslam::testing::scratch_dir("slam-sem-every").string();
  every.semantic_mode = "hier";
  every.tree_path = std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json";
  run_slam(*dataset, config, every);
  RunOptions sampled = every;
  sampled.out_dir = hierslam::testing::scratch_dir("slam-sem-sampled").string();
  config.mapping.semantic_pixels = k.width * k.height / 4;
  const RunMetrics m = run_slam(*dataset, config, sampled);
  EXPECT_GT(m.values.at("miou_pct"), 60.0) << "mIoU " << m.values.at("miou_pct");
  EXPECT_NE(read_file(fs::path(every.out_dir) / "semantic_head.json"),
            read_file(fs::path(sampled.out_dir) / "semantic_head.json"));
}

// mapping.semantic_init "labels" through SlamSystem: frame 0's Gaussians start at the codes
// of their pixels' classes (the map as add_gaussians_from_depth seeds it with the labels), and
// the same holds for the Gaussians a later frame's densification adds.
TEST(SlamRun, SemanticInitFromLabelsSeedsEveryNewGaussian) {
  DatasetOptions opts;
  opts.max_frames = 6;
  const auto dataset = open_dataset("replica", sequence_root().string(), "room", opts);
  const ClassTree tree = ClassTree::load(std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json");
  SlamConfig config = test_config();
  config.mapping.first_frame_iterations = 0;  // frame 0's map stays as seeded
  config.mapping.iterations = 0;
  config.mapping.semantic_init = "labels";
  SlamSystem system(config, dataset->intrinsics(), make_cpu_rasterizer(), dataset->size(), &tree);
  const Frame f0 = dataset->load(0);
  system.process(f0);
  GaussianMap expected(tree.dims());
  add_gaussians_from_depth(expected, f0.color, f0.depth, f0.intrinsics, se3_inverse(system.trajectory()[0]),
                           nullptr, 0, &f0.labels, &tree);
  ASSERT_EQ(system.map().size(), expected.size());
  EXPECT_EQ(0, std::memcmp(system.map().semantics(), expected.semantics(),
                           expected.size() * size_t(tree.dims()) * sizeof(float)));
  // Later frames (no mapping iterations, so the new ones stay as seeded): every Gaussian
  // densification adds holds a code, one 1 per level and 0 elsewhere.
  size_t added = 0;
  for (size_t i = 1; i < dataset->size(); ++i) {
    system.track(dataset->load(i));
    if (!system.mapping_due(int(i))) continue;
    const size_t before = system.map().size();
    added += system.map_step().gaussians_added;
    for (size_t g = before; g < system.map().size(); ++g) {
      const float* h = system.map().semantics() + g * size_t(tree.dims());
      for (int l = 0; l < tree.num_levels(); ++l) {
        int ones = 0;
        for (int d = tree.level_offset(l); d < tree.level_offset(l + 1); ++d) {
          EXPECT_TRUE(h[d] == 0.f || h[d] == 1.f) << "Gaussian " << g << " dim " << d;
          ones += h[d] == 1.f;
        }
        EXPECT_EQ(ones, 1) << "Gaussian " << g << " level " << l;
      }
    }
  }
  EXPECT_GT(added, 0u);

  // A name the choice does not know is refused when the system is made.
  SlamConfig typo = config;
  typo.mapping.semantic_init = "label";
  EXPECT_THROW(SlamSystem(typo, dataset->intrinsics(), make_cpu_rasterizer(), dataset->size(), &tree), Error);
}

// (Separate from the hierarchical run above so that ctest runs them side by side.)
TEST(SlamRun, FlatSemanticsAreScoredPerLevelOfTheTree) {
  // Flat mode: one level of 102 channels, scored per level of the same tree by mapping its
  // predicted classes up the tree, so that the two modes compare level by level.
  DatasetOptions opts;
  const SlamConfig config = test_config();
  RunOptions flat;
  flat.out_dir = hierslam::testing::scratch_dir("slam-sem-flat").string();
  flat.semantic_mode = "flat";
  flat.tree_path = std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json";
  DatasetOptions short_opts = opts;
  short_opts.max_frames = 5;
  const auto short_dataset = open_dataset("replica", sequence_root().string(), "room", short_opts);
  const RunMetrics mf = run_slam(*short_dataset, config, flat);
  ASSERT_EQ(mf.miou_levels_pct.size(), 6u);
  EXPECT_GT(mf.values.at("miou_pct"), 80.0);
  EXPECT_GT(mf.miou_levels_pct[0], 80.0);
  EXPECT_EQ(load_map_ply((fs::path(flat.out_dir) / "map.ply").string()).semantic_dims(), 102);
  // 102 floats per Gaussian at least (the hierarchical mode's tree has 27).
  EXPECT_GE(mf.values.at("semantic_bytes"), mf.values.at("num_gaussians") * 102 * sizeof(float));
}

TEST(SlamRun, SemanticsWithoutLabelImagesAreRefused) {
  // A tree whose classes the data lacks is not the problem of a missing label image: a
  // dataset without labels is refused.
  DatasetOptions opts;
  opts.max_frames = 8;
  SlamConfig config = test_config();
  RunOptions full;
  full.semantic_mode = "hier";
  full.tree_path = std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json";
  DatasetOptions no_labels = opts;
  no_labels.load_labels = false;
  const auto unlabelled = open_dataset("replica", sequence_root().string(), "room", no_labels);
  RunOptions bad = full;
  bad.out_dir = hierslam::testing::scratch_dir("slam-sem-bad").string();
  EXPECT_THROW(run_slam(*unlabelled, config, bad), Error);
}
