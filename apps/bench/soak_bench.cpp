// hierslam_bench soak: does memory stay bounded on a long sequence? Generates a room sequence
// (--frames at --width x --height), then runs SLAM over it twice, each run in a process of its
// own (this program again, with --single; both at once) so that each peak RSS is its own: once with
// mapping.keyframe_memory_mb = --budget-mb (keyframes spill to the run folder) and once with
// no budget. Each run samples VmHWM (peak RSS) and VmRSS from /proc/self/status, the keyframe
// bytes in memory and spilled, and the map size every --sample-every frames. Prints one JSON
// object (also written to soak.json) with the figures the keyframe-memory issue targets: peak
// RSS at frames 500, 1000 and the last, their ratio, the largest keyframe bytes held against
// the budget, and whether both runs gave the same trajectory and map, bit for bit; plots peak
// RSS against frames for both runs (soak_rss.png).
#include "bench/soak_bench.h"

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <hierslam/error.h>
#include <hierslam/map_io.h>
#include <hierslam/rasterizer.h>
#include <hierslam/slam.h>
#include <hierslam/synth.h>
#include <hierslam/visualization.h>

#include "common/cli.h"
#include "common/util.h"

namespace hierslam::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A "Vm...:  1234 kB" line of /proc/self/status, in MiB (-1 when absent).
double proc_status_mb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1)) / 1024.0;
  return -1;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw Error(p.string() + ": cannot read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// One run over the sequence in this process: writes result.json (samples and totals),
// traj.bin (the world-to-camera matrices as doubles) and map.ply into `out`.
int single_run(const fs::path& data, const std::string& config_path, double budget_mb, size_t sample_every,
               const fs::path& out) {
  SlamConfig config = load_slam_config(config_path);
  config.mapping.keyframe_memory_mb = budget_mb;
  config.checkpoint_every = 0;  // the soak measures the loop, not the checkpoints
  const auto dataset = open_dataset("replica", data.string(), "soak");
  fs::create_directories(out);
  SlamSystem slam(config, dataset->intrinsics(), make_cpu_rasterizer(), dataset->size());
  slam.set_keyframe_spill_file((out / "keyframes.bin").string());
  const double budget_bytes = budget_mb * 1024 * 1024;
  json samples = json::array();
  double max_keyframe_bytes = 0;
  size_t over_budget_frames = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const size_t N = dataset->size();
  for (size_t i = 0; i < N; ++i) {
    slam.process(dataset->load(i));
    const double kb = double(slam.keyframe_bytes());
    max_keyframe_bytes = std::max(max_keyframe_bytes, kb);
    if (budget_mb > 0 && kb > budget_bytes) ++over_budget_frames;
    const size_t done = i + 1;
    if (done % sample_every == 0 || done == N || done == 1) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      samples.push_back({{"frames", done},
                         {"peak_rss_mb", proc_status_mb("VmHWM")},
                         {"rss_mb", proc_status_mb("VmRSS")},
                         {"keyframes", slam.keyframe_count()},
                         {"keyframe_bytes", slam.keyframe_bytes()},
                         {"keyframe_spilled_bytes", slam.keyframe_spilled_bytes()},
                         {"gaussians", slam.map().size()},
                         {"seconds", seconds}});
      std::fprintf(stderr, "  budget %g MiB: frame %zu/%zu, peak RSS %.1f MiB, keyframes %.1f MiB in memory, "
                   "%.1f MiB spilled, %zu Gaussians, %.0f s\n", budget_mb, done, N, proc_status_mb("VmHWM"),
                   kb / 1048576.0, slam.keyframe_spilled_bytes() / 1048576.0, slam.map().size(), seconds);
    }
  }
  {
    std::ofstream traj(out / "traj.bin", std::ios::binary);
    for (const Mat4& m : slam.trajectory())
      traj.write(reinterpret_cast<const char*>(m.data()), sizeof(double) * 16);
    if (!traj) throw Error((out / "traj.bin").string() + ": cannot write");
  }
  save_map_ply((out / "map.ply").string(), slam.map());
  const json result = {{"budget_mb", budget_mb},
                       {"samples", samples},
                       {"max_keyframe_bytes", max_keyframe_bytes},
                       {"frames_over_budget", over_budget_frames},
                       {"keyframe_spilled_bytes", slam.keyframe_spilled_bytes()}};
  std::ofstream(out / "result.json") << result.dump(2) << "\n";
  return 0;
}

// The sample at `frames` (the last one at or before it).
const json& sample_at(const json& result, size_t frames) {
  const json* best = &result["samples"][0];
  for (const json& s : result["samples"])
    if (s["frames"].get<size_t>() <= frames) best = &s;
  return *best;
}

}  // namespace

int run_soak_bench(int argc, char** argv) {
  cli::Parser args("hierslam_bench soak",
                   "Peak RSS over a long generated sequence, with a keyframe memory budget that "
                   "forces spilling and without one; prints one JSON object (also soak.json) and "
                   "plots peak RSS against frames (soak_rss.png).");
  args.command({"soak"}, "soak: memory over a long sequence");
  args.option("--frames", "N", "frames of the generated sequence", "2000");
  args.option("--width", "W", "image width (used as generated: the config's data.* is not applied)", "96");
  args.option("--height", "H", "image height", "54");
  args.option("--config", "FILE", "SLAM config (its mapping.keyframe_memory_mb is replaced)",
              "configs/soak_fast.json");
  args.option("--budget-mb", "MiB", "keyframe memory budget of the bounded run", "1");
  args.option("--sample-every", "K", "frames between memory samples", "25");
  args.option("--seed", "S", "seed of the generated room", "7");
  args.option("--out", "DIR", "output folder (default runs/soak-<time>)");
  args.option("--single", "MiB", "internal: run once with this budget over --data into --out");
  args.option("--data", "DIR", "internal: the generated sequence of --single");
  args.parse(argc, argv);
  const size_t sample_every = size_t(std::max(1L, args.get_int("--sample-every")));
  try {
    if (args.has("--single"))
      return single_run(args.get("--data"), args.get("--config"), args.get_double("--single"), sample_every,
                        args.get("--out"));

    const int frames = int(args.get_int("--frames")), W = int(args.get_int("--width")),
              H = int(args.get_int("--height"));
    const double budget = args.get_double("--budget-mb");
    if (frames < 2) args.fail("--frames must be at least 2");
    if (!(budget > 0)) args.fail("--budget-mb must be positive (the bounded run needs a budget)");
    const fs::path out = args.has("--out") ? fs::path(args.get("--out")) : fs::path("runs") / ("soak-" + cli::timestamp_now());
    fs::create_directories(out);
    SynthOptions so;
    so.frames = frames, so.width = W, so.height = H, so.seed = uint64_t(args.get_int("--seed"));
    std::fprintf(stderr, "generating %d frames at %dx%d into %s\n", frames, W, H, (out / "data").c_str());
    write_synth_sequence(so, (out / "data").string(), "soak", false);

    // Each run in a process of its own, so that each peak RSS is that run's alone; the two run
    // at the same time (their timings are not the figures here, their memory is).
    const std::string self = fs::read_symlink("/proc/self/exe").string();
    std::string script;
    for (const double b : {budget, 0.0}) {
      const std::string name = b > 0 ? "bounded" : "unbounded";
      const std::string cmd = quoted(self) + " soak --single " + std::to_string(b) + " --data " +
                              quoted((out / "data").string()) + " --config " + quoted(args.get("--config")) +
                              " --sample-every " + std::to_string(sample_every) + " --out " +
                              quoted((out / name).string());
      std::fprintf(stderr, "%s run: %s\n", name.c_str(), cmd.c_str());
      script += b > 0 ? cmd + " & first=$!; " : cmd + "; second=$?; wait $first; exit $(( $? | second ))";
    }
    const int rc = std::system(script.c_str());
    if (rc != 0) throw Error("a run failed (exit status " + std::to_string(WEXITSTATUS(rc)) + "; see above)");
    json runs = json::object();
    for (const char* name : {"bounded", "unbounded"})
      runs[name] = json::parse(read_bytes(out / name / "result.json"));
    const json& bounded = runs["bounded"];
    const size_t last = size_t(frames);
    const auto peak = [&](const json& r, size_t f) { return sample_at(r, f)["peak_rss_mb"].get<double>(); };
    json figures = {
        {"frames", frames},
        {"size", std::to_string(W) + "x" + std::to_string(H)},
        {"config", args.get("--config")},
        {"budget_mb", budget},
        {"peak_rss_mb_at_500", peak(bounded, 500)},
        {"peak_rss_mb_at_1000", peak(bounded, 1000)},
        {"peak_rss_mb_at_last", peak(bounded, last)},
        {"peak_rss_ratio_last_over_500", peak(bounded, last) / peak(bounded, 500)},
        {"unbounded_peak_rss_mb_at_500", peak(runs["unbounded"], 500)},
        {"unbounded_peak_rss_mb_at_last", peak(runs["unbounded"], last)},
        {"max_keyframe_bytes_in_memory", bounded["max_keyframe_bytes"]},
        {"budget_bytes", budget * 1024 * 1024},
        {"frames_over_budget", bounded["frames_over_budget"]},
        {"keyframe_spilled_bytes", bounded["keyframe_spilled_bytes"]},
        {"unbounded_keyframe_bytes", sample_at(runs["unbounded"], last)["keyframe_bytes"]},
        {"keyframes", sample_at(bounded, last)["keyframes"]},
        {"gaussians", sample_at(bounded, last)["gaussians"]},
        {"seconds_bounded", sample_at(bounded, last)["seconds"]},
        {"seconds_unbounded", sample_at(runs["unbounded"], last)["seconds"]},
        {"same_trajectory", read_bytes(out / "bounded" / "traj.bin") == read_bytes(out / "unbounded" / "traj.bin")},
        {"same_map", read_bytes(out / "bounded" / "map.ply") == read_bytes(out / "unbounded" / "map.ply")},
    };
    std::vector<PlotSeries> series;
    for (const auto& [name, r] : runs.items()) {
      PlotSeries s;
      char label[96];
      std::snprintf(label, sizeof label, name == "bounded" ? "bounded: keyframes <= %g MiB" : "unbounded", budget);
      s.name = label;
      for (const json& p : r["samples"]) {
        s.x.push_back(p["frames"].get<double>());
        s.y.push_back(p["peak_rss_mb"].get<double>());
      }
      series.push_back(s);
    }
    save_line_plot((out / "soak_rss.png").string(), series,
                   "peak RSS, " + std::to_string(W) + "x" + std::to_string(H) + " generated room", "frames",
                   "peak RSS (MiB)");
    std::ofstream(out / "soak.json") << figures.dump(2) << "\n";
    std::cout << figures.dump() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "hierslam_bench soak: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace hierslam::bench
