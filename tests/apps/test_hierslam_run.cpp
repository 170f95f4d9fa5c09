// hierslam_run as a user runs it: the --out folder policy, range-checked flags, resume with
// every saved setting, run.json's absolute paths, Ctrl-C, warnings, and no litter on refusal.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include <hierslam/slam.h>
#include <hierslam/synth.h>

#include "test_support.h"

namespace fs = std::filesystem;
using namespace hierslam;
using namespace hierslam::testing;

namespace {

struct Result {
  int code = -1;
  std::string out, err;
};

// Runs hierslam_run with `args` (a shell word list) in `cwd`, `env` (NAME=value words) set.
Result run(const std::string& args, const fs::path& cwd = fs::current_path(), const std::string& env = "") {
  static int n = 0;
  const fs::path log = hierslam::testing::scratch_dir("cli-log-" + std::to_string(n++));
  const std::string cmd = "cd '" + cwd.string() + "' && " + (env.empty() ? "" : "env " + env + " ") + "'" +
                          std::string(HIERSLAM_BIN_DIR) +
                          "/hierslam_run' " + args + " --quiet > '" + (log / "out").string() + "' 2> '" +
                          (log / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(log / "out");
  r.err = read_file(log / "err");
  return r;
}

// A tiny generated Replica-layout sequence and a cheap config, made once.
struct Fixture {
  fs::path root, config, slow_config;
  fs::path big_root;  // one larger frame: stopping (an iteration, the checkpoint) takes a while
};
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    f.root = hierslam::testing::scratch_dir("cli-seq");
    SynthOptions o;
    o.frames = 3, o.width = 64, o.height = 48, o.seed = 2;
    write_synth_sequence(o, f.root.string(), "room", false);
    SlamConfig c;
    c.tracking.iterations = 5;
    c.mapping.iterations = 5;
    c.mapping.first_frame_iterations = 10;
    c.mapping.map_every = 2;
    c.checkpoint_every = 2;
    f.config = f.root / "tiny.json";
    std::ofstream(f.config) << slam_config_to_json(c);
    // Frame 0's mapping step alone would take minutes: only an interrupt ends it early.
    c.mapping.first_frame_iterations = 100000;  // the most the config takes
    f.slow_config = f.root / "slow.json";
    std::ofstream(f.slow_config) << slam_config_to_json(c);
    f.big_root = hierslam::testing::scratch_dir("cli-big-seq");
    o.frames = 1, o.width = 480, o.height = 360;
    write_synth_sequence(o, f.big_root.string(), "room", false);
    return f;
  }();
  return f;
}

std::string base_args(const fs::path& out, const fs::path& config = fixture().config,
                      const fs::path& root = fixture().root) {
  return "--dataset replica --seq room --data-root '" + root.string() + "' --config '" +
         config.string() + "' --out '" + out.string() + "'";
}

}  // namespace

TEST(HierslamRun, ANonEmptyOutIsRefusedUnlessOverwrite) {
  const fs::path out = hierslam::testing::scratch_dir("cli-out") / "run";
  ASSERT_EQ(run(base_args(out)).code, 0);
  std::ofstream(out / "renders" / "stale.png") << "old";
  const std::string metrics = read_file(out / "metrics.json");

  const Result again = run(base_args(out));
  EXPECT_EQ(again.code, 1);
  EXPECT_TRUE(contains(again.err, "exists and is not empty")) << again.err;
  EXPECT_TRUE(contains(again.err, "--overwrite")) << again.err;
  EXPECT_EQ(read_file(out / "metrics.json"), metrics) << "the earlier run is untouched";

  const Result cleared = run(base_args(out) + " --overwrite");
  EXPECT_EQ(cleared.code, 0) << cleared.err;
  EXPECT_FALSE(fs::exists(out / "renders" / "stale.png")) << "--overwrite clears the folder first";
  EXPECT_TRUE(fs::exists(out / "metrics.json"));

  // --overwrite never clears a folder that is not a run's.
  const fs::path other = hierslam::testing::scratch_dir("cli-out-other");
  std::ofstream(other / "thesis.tex") << "precious";
  const Result refused = run(base_args(other) + " --overwrite");
  EXPECT_EQ(refused.code, 1);
  EXPECT_TRUE(contains(refused.err, "not a hierslam_run output folder")) << refused.err;
  EXPECT_TRUE(fs::exists(other / "thesis.tex"));
}

TEST(HierslamRun, IntegerFlagsAreRangeChecked) {
  const fs::path out = hierslam::testing::scratch_dir("cli-flags") / "run";
  for (const char* bad : {"--max-frames 4294967298", "--max-frames 0", "--max-frames -3", "--stride 0",
                          "--stride 99999999999999999999"}) {
    const Result r = run(base_args(out) + " " + bad);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_TRUE(contains(r.err, std::string(bad).substr(0, std::string(bad).find(' ')))) << r.err;
    EXPECT_FALSE(fs::exists(out)) << bad << ": a refused run leaves no folder";
  }
}

TEST(HierslamRun, ResumeRestoresEverySettingWithAbsolutePaths) {
  const fs::path out = hierslam::testing::scratch_dir("cli-resume") / "run";
  const std::string tree = std::string(HIERSLAM_SOURCE_DIR) + "/data/trees/replica.json";
  ASSERT_EQ(run(base_args(out) + " --semantic hier --tree '" + tree + "' --max-frames 2").code, 0);
  const nlohmann::json saved = nlohmann::json::parse(read_file(out / "run.json"));
  EXPECT_TRUE(fs::path(saved["data_root"].get<std::string>()).is_absolute());
  EXPECT_TRUE(fs::path(saved["config"].get<std::string>()).is_absolute());
  EXPECT_EQ(saved["semantic"], "hier");

  // From another folder, with none of the flags: the semantic mode, tree and frame count come back.
  const Result resumed = run("--resume '" + out.string() + "'", fs::temp_directory_path());
  EXPECT_EQ(resumed.code, 0) << resumed.err;
  const nlohmann::json metrics = nlohmann::json::parse(read_file(out / "metrics.json"));
  EXPECT_EQ(metrics["semantic_mode"], "hier");
  EXPECT_EQ(metrics["frames"], 2.0);
  // Hier mode decodes its levels as the best path and reports greedy's figures beside them.
  EXPECT_EQ(saved["decode"], "path_head");
  EXPECT_EQ(metrics["decoder"], "path_head");
  EXPECT_EQ(metrics["miou_levels_greedy_pct"].size(), metrics["miou_levels_pct"].size());

  // A flag that contradicts the saved setting is refused.
  const Result contradicted = run("--resume '" + out.string() + "' --semantic none");
  EXPECT_EQ(contradicted.code, 2);
  EXPECT_TRUE(contains(contradicted.err, "differs from the resumed run")) << contradicted.err;
  const Result other_decoder = run("--resume '" + out.string() + "' --decode greedy");
  EXPECT_EQ(other_decoder.code, 2);
  EXPECT_TRUE(contains(other_decoder.err, "--decode greedy differs from the resumed run")) << other_decoder.err;
}

TEST(HierslamRun, DecodeNamesTheDecoder) {
  const fs::path out = hierslam::testing::scratch_dir("cli-decode") / "run";
  const Result r = run(base_args(out) + " --decode viterbi");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "--decode: tree decoder 'viterbi' (choose path, path_head or greedy)")) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(HierslamRun, LiveMapIsRemovedWhenTheRunHasItsMap) {
  // The snapshot's content after each mapping step is tests/slam/test_live_map.cpp's; here the
  // flag as a user gives it, with --resume too.
  const fs::path out = hierslam::testing::scratch_dir("cli-live-map") / "run";
  const Result r = run(base_args(out) + " --live-map");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "map.ply"));
  EXPECT_FALSE(fs::exists(out / "map_live.ply"));
  EXPECT_FALSE(fs::exists(out / "map_live.ply.tmp"));
  const Result resumed = run("--resume '" + out.string() + "' --live-map");
  EXPECT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_FALSE(fs::exists(out / "map_live.ply"));
}

TEST(HierslamRun, ASimdVariantTheProcessorLacksIsAnErrorNamingIt) {
  const fs::path out = hierslam::testing::scratch_dir("cli-simd") / "run";
  const Result r = run(base_args(out), fs::current_path(), "HIERSLAM_SIMD=avx9000");
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(contains(r.err, "HIERSLAM_SIMD=avx9000: not available on this processor")) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(HierslamRun, WarningsAndARefusedRunLeavesNothing) {
  const fs::path out = hierslam::testing::scratch_dir("cli-warn") / "run";
  const Result r = run(base_args(out) + " --tree nowhere.json --max-frames 1");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "--tree nowhere.json is ignored without --semantic")) << r.err;

  // A sequence whose frame 0 depth is corrupt fails inside the run: the folder goes again.
  const fs::path broken = hierslam::testing::scratch_dir("cli-broken-seq");
  fs::copy(fixture().root, broken, fs::copy_options::recursive);
  std::ofstream(broken / "room" / "results" / "depth000000.png", std::ios::trunc) << "not a png";
  const fs::path out2 = hierslam::testing::scratch_dir("cli-broken") / "run";
  const Result failed = run("--dataset replica --seq room --data-root '" + broken.string() + "' --config '" +
                            fixture().config.string() + "' --out '" + out2.string() + "'");
  EXPECT_EQ(failed.code, 1);
  EXPECT_TRUE(contains(failed.err, "depth000000.png")) << failed.err;
  EXPECT_FALSE(fs::exists(out2)) << "no config.json, run.json or empty folders left behind";
}

TEST(HierslamRun, CtrlCIsAcknowledgedAndStopsWithinTheIteration) {
  for (const bool twice : {false, true}) {
    const fs::path out = hierslam::testing::scratch_dir(twice ? "cli-sigint2" : "cli-sigint") / "run";
    const fs::path log = out.parent_path() / "log";
    fixture();  // made before the fork, not in the child
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string cmd = "exec '" + std::string(HIERSLAM_BIN_DIR) + "/hierslam_run' " +
                              base_args(out, fixture().slow_config, twice ? fixture().big_root : fixture().root) +
                              " > '" + log.string() + ".out' 2> '" +
                              log.string() + ".err'";
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait for the first line (printed when the run starts), then let frame 0's mapping begin.
    for (int i = 0; i < 600 && !contains(read_file(log.string() + ".out"), "hierslam_run:"); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const auto t0 = std::chrono::steady_clock::now();
    kill(pid, SIGINT);
    if (twice) {
      // Once the first is acknowledged, while the run finishes its iteration and writes the
      // checkpoint of a 480x360 map.
      for (int i = 0; i < 20000 && !contains(read_file(log.string() + ".err"), "interrupt: stopping"); ++i)
        std::this_thread::sleep_for(std::chrono::microseconds(500));
      kill(pid, SIGINT);
    }
    int status = 0;
    // Frame 0's mapping step has 100000 iterations: only a stop inside it ends this soon.
    for (int i = 0; i < 1200 && waitpid(pid, &status, WNOHANG) == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (waitpid(pid, &status, WNOHANG) == 0 && seconds >= 60) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      FAIL() << "hierslam_run did not stop within 60 s of Ctrl-C";
    }
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 130);
    const std::string err = read_file(log.string() + ".err");
    EXPECT_TRUE(contains(err, "interrupt: stopping within this iteration")) << err;
    if (twice) {
      EXPECT_TRUE(contains(err, "second interrupt, exiting now")) << err;
    } else {
      EXPECT_TRUE(fs::exists(out / "checkpoints" / "latest.bin")) << err;
      EXPECT_TRUE(contains(err, "interrupted in frame 0")) << err;
    }
  }
}
