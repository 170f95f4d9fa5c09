// hierslam_run: RGB-D SLAM over a dataset sequence (FORMATS.md). Thin: parses the flags,
// opens the dataset and the config, shows progress, and prints the metrics at the end; the
// run itself is hierslam::run_slam.
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>
#include <hierslam/run.h>

#include "common/cli.h"
#include "common/util.h"
#include "common/progress.h"

using namespace hierslam;
namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }


void print_metrics(const RunMetrics& m) {
  const auto row = [&](const char* label, const char* key, const char* unit, const char* fmt = "%.3f") {
    const auto it = m.values.find(key);
    if (it == m.values.end()) return;
    char value[64];
    std::snprintf(value, sizeof value, fmt, it->second);
    std::printf("  %-26s %12s %s\n", label, value, unit);
  };
  std::printf("\nmetrics\n");
  row("frames", "frames", "", "%.0f");
  row("ATE RMSE", "ate_rmse_cm", "cm");
  row("ATE mean (papers' 'RMSE')", "ate_mean_cm", "cm");
  row("PSNR", "psnr_db", "dB", "%.2f");
  row("SSIM", "ssim", "");
  row("MS-SSIM", "ms_ssim", "");
  row("depth L1", "depth_l1_cm", "cm");
  row("Gaussians", "num_gaussians", "", "%.0f");
  row("map", "map_bytes", "bytes", "%.0f");
  row("tracking", "tracking_ms_per_iter", "ms / iteration", "%.1f");
  row("tracking renders", "tracking_renders_per_frame", "per frame", "%.1f");
  row("mapping", "mapping_ms_per_iter", "ms / iteration", "%.1f");
  row("time", "seconds_per_frame", "s / frame", "%.2f");
  row("render", "render_fps", "FPS", "%.1f");
  row("tracking failures", "tracking_failures", "frames", "%.0f");
  row("peak memory", "peak_rss_mb", "MB", "%.0f");
  row("mIoU", "miou_pct", "%", "%.2f");
  for (size_t l = 0; l < m.miou_levels_pct.size(); ++l)
    std::printf("  %-26s %12.2f %%\n", ("mIoU level " + std::to_string(l)).c_str(), m.miou_levels_pct[l]);
  row("semantic storage", "semantic_bytes", "bytes", "%.0f");
}

}  // namespace

int main(int argc, char** argv) {
  cli::Parser args("hierslam_run", "Dense RGB-D SLAM with a Gaussian-splatting map.");
  args.option("--dataset", "KIND", "replica, scannet, tum or icl");
  args.option("--seq", "NAME", "sequence folder under the data root");
  args.option("--data-root", "DIR", "folder holding the sequence (default: data/<dataset>)");
  args.option("--config", "FILE", "config JSON (default: configs/<dataset>.json)");
  args.option("--out", "DIR", "output folder (default: runs/<dataset>-<seq>-<YYYYmmdd-HHMMSS>)");
  args.option("--max-frames", "N", "use at most N frames", "-1");
  args.option("--stride", "S", "use every S-th frame", "1");
  args.option("--backend", "NAME", "rasterizer: cpu, vulkan, vulkan:<device> or auto", "cpu");
  args.option("--semantic", "MODE", "none, flat or hier", "none");
  args.option("--tree", "FILE", "class tree for --semantic flat|hier");
  args.option("--resume", "DIR", "continue the interrupted run in DIR (its config and dataset)");
  args.flag("--quiet", "no progress line");
  args.parse(argc, argv);

  try {
    RunOptions options;
    nlohmann::json run_args;
    std::string config_path = args.get("--config");
    if (args.has("--resume")) {
      options.out_dir = args.get("--resume");
      options.resume = true;
      const fs::path saved = fs::path(options.out_dir) / "run.json";
      std::ifstream in(saved);
      if (!in) throw Error(saved.string() + ": not found; is " + options.out_dir + " a hierslam_run output folder?");
      run_args = nlohmann::json::parse(in, nullptr, false);
      if (run_args.is_discarded()) throw Error(saved.string() + ": not valid JSON");
      if (config_path.empty()) config_path = (fs::path(options.out_dir) / "config.json").string();
    }
    const auto pick = [&](const char* flag, const char* key, const std::string& fallback) {
      if (args.has(flag)) return args.get(flag);
      if (run_args.contains(key)) return run_args[key].get<std::string>();
      return fallback;
    };
    const std::string kind = pick("--dataset", "dataset", "");
    const std::string seq = pick("--seq", "seq", "");
    if (kind.empty() || seq.empty()) args.fail("--dataset and --seq are required (or --resume DIR)");
    const std::string root = pick("--data-root", "data_root", "data/" + kind);
    if (config_path.empty()) config_path = "configs/" + kind + ".json";
    const std::string semantic = args.get("--semantic");
    if (semantic != "none" && semantic != "flat" && semantic != "hier")
      args.fail("--semantic must be none, flat or hier, got '" + semantic + "'");
    options.semantic_mode = semantic;
    if (semantic != "none") {
      options.tree_path = pick("--tree", "tree", "data/trees/" + kind + ".json");
      if (!fs::exists(options.tree_path))
        throw Error("--semantic " + semantic + " needs a class tree: " + options.tree_path +
                    (args.has("--tree") ? " does not exist" : " does not exist; give one with --tree FILE"));
    }
    options.backend = args.get("--backend");
    if (options.backend == "auto") {
      // Decide here, so that the log, the metrics and a resumed run name the backend used.
      std::string note;
      options.backend = resolve_backend("auto", &note);
      if (!note.empty()) std::fprintf(stderr, "hierslam_run: %s\n", note.c_str());
    }
    if (!options.resume)
      options.out_dir = args.has("--out") ? args.get("--out")
                                          : "runs/" + kind + "-" + seq + "-" + cli::timestamp_now();

    const SlamConfig config = load_slam_config(config_path);
    DatasetOptions dopts;
    dopts.downscale = config.downscale;
    dopts.crop_edge = config.crop_edge;
    dopts.max_frames = args.has("--max-frames") || !run_args.contains("max_frames")
                           ? int(args.get_int("--max-frames"))
                           : run_args["max_frames"].get<int>();
    dopts.stride = args.has("--stride") || !run_args.contains("stride")
                       ? int(args.get_int("--stride"))
                       : run_args["stride"].get<int>();
    dopts.load_labels = semantic != "none";
    const auto dataset = open_dataset(kind, root, seq, dopts);

    fs::create_directories(options.out_dir);
    if (!options.resume) {
      nlohmann::json saved = {{"dataset", kind}, {"seq", seq}, {"data_root", root},
                              {"config", config_path}, {"max_frames", dopts.max_frames},
                              {"stride", dopts.stride}, {"backend", options.backend},
                              {"semantic", semantic}, {"tree", options.tree_path}};
      std::ofstream(fs::path(options.out_dir) / "run.json") << saved.dump(2) << "\n";
    }
    const Intrinsics K = dataset->intrinsics();
    std::printf("hierslam_run: %s %s, %zu frames of %dx%d, config %s, tracker %s, backend %s, out %s\n",
                kind.c_str(), dataset->path().c_str(), dataset->size(), K.width, K.height,
                config_path.c_str(), config.tracking.optimizer.c_str(), options.backend.c_str(),
                options.out_dir.c_str());
    std::fflush(stdout);

    cli::Progress progress("frame", dataset->size());
    const bool quiet = args.get_switch("--quiet");
    options.on_frame = [&](const FrameReport& r, size_t done, size_t) {
      if (quiet) return;
      char status[160];
      if (r.tracked)
        std::snprintf(status, sizeof status, "track loss %.4g (%d it)%s%s", r.tracking.final_loss,
                      r.tracking.iterations, r.mapped ? ", mapped" : "",
                      r.tracking.failed ? ", TRACKING FAILED" : "");
      else
        std::snprintf(status, sizeof status, "map seeded%s", r.mapped ? ", mapped" : "");
      progress.update(done, status);
    };
    options.on_message = [](const std::string& m) { std::fprintf(stderr, "\n[hierslam] %s\n", m.c_str()); };
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    options.should_stop = [] { return g_stop != 0; };

    const RunMetrics metrics = run_slam(*dataset, config, options);
    if (metrics.stopped) return 130;
    print_metrics(metrics);
    std::printf("\nwritten: %s/{traj_est.txt,traj_gt.txt,metrics.json,map.ply,trajectory.png,renders/}\n",
                options.out_dir.c_str());
  } catch (const std::exception& e) {
    std::cerr << "hierslam_run: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
