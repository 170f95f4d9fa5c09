// A short SLAM run with the Vulkan backend gives the CPU backend's trajectory (to 1e-4 m and
// 1e-4 in the quaternion). Skips without a Vulkan device.
#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>
#include <hierslam/run.h>
#include <hierslam/synth.h>

#include "test_support.h"

using namespace hierslam;
namespace fs = std::filesystem;

namespace {

std::vector<std::vector<double>> read_trajectory(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::vector<double> v(8);
    for (double& x : v) s >> x;
    if (s) rows.push_back(v);
  }
  return rows;
}

}  // namespace

TEST(VulkanSlam, ShortRunMatchesTheCpuTrajectory) {
  try {
    make_vulkan_rasterizer();
  } catch (const Error& e) {
    GTEST_SKIP() << "no Vulkan device: " << e.what();
  }
  const fs::path seq = hierslam::testing::scratch_dir("vulkan-slam-seq");
  SynthOptions o;
  o.frames = 4, o.width = 64, o.height = 48, o.seed = 5;
  write_synth_sequence(o, seq.string(), "room", false);
  const auto dataset = open_dataset("replica", seq.string(), "room");

  SlamConfig config;
  config.tracking.iterations = 8;
  config.mapping.iterations = 4;
  config.mapping.first_frame_iterations = 15;
  config.mapping.map_every = 2;
  config.mapping.keyframe_every = 2;
  config.mapping.window = 3;
  config.checkpoint_every = 100;

  // The default (atomic) backward; HIERSLAM_VULKAN_DETERMINISTIC=1 in the environment runs the
  // same test in deterministic mode (gradients summed in the CPU's key-slot order; about 8x
  // slower on lavapipe).
  if (!std::getenv("HIERSLAM_VULKAN_DETERMINISTIC")) setenv("HIERSLAM_VULKAN_DETERMINISTIC", "0", 1);
  // One OpenMP thread: the CPU backend's results do not depend on the thread count, and on a
  // shared, loaded machine its barriers otherwise wait on descheduled threads.
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  std::vector<std::vector<std::vector<double>>> trajectories;
  for (const char* backend : {"cpu", "vulkan"}) {
    RunOptions opts;
    opts.backend = backend;
    opts.out_dir = hierslam::testing::scratch_dir(std::string("vulkan-slam-") + backend).string();
    const auto t0 = std::chrono::steady_clock::now();
    const RunMetrics m = run_slam(*dataset, config, opts);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_FALSE(m.stopped);
    trajectories.push_back(read_trajectory(fs::path(opts.out_dir) / "traj_est.txt"));
    std::printf("%s: ATE %.4f cm, %.1f s\n", backend, m.values.at("ate_rmse_cm"), s);
  }
  omp_set_num_threads(threads);
  ASSERT_EQ(trajectories[0].size(), 4u);
  ASSERT_EQ(trajectories[1].size(), trajectories[0].size());
  double worst_t = 0, worst_q = 0;
  for (size_t i = 0; i < trajectories[0].size(); ++i) {
    const auto& a = trajectories[0][i];
    const auto& b = trajectories[1][i];
    for (int k = 1; k <= 3; ++k) worst_t = std::max(worst_t, std::fabs(a[k] - b[k]));
    // q and -q are the same rotation.
    double same = 0, flipped = 0;
    for (int k = 4; k <= 7; ++k) {
      same = std::max(same, std::fabs(a[k] - b[k]));
      flipped = std::max(flipped, std::fabs(a[k] + b[k]));
    }
    worst_q = std::max(worst_q, std::min(same, flipped));
  }
  std::printf("largest difference: translation %.3g m, quaternion %.3g\n", worst_t, worst_q);
  EXPECT_LT(worst_t, 1e-4);
  EXPECT_LT(worst_q, 1e-4);
}
