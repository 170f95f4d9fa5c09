// hierslam_run: RGB-D SLAM over a dataset sequence (docs/formats.md). Thin: parses the flags,
// opens the dataset and the config, shows progress, and prints the metrics at the end; the
// run itself is hierslam::run_slam.
#include <unistd.h>

#include <climits>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include <hierslam/error.h>
#include <hierslam/interrupt.h>
#include <hierslam/rasterizer.h>
#include <hierslam/run.h>

#include "common/cli.h"
#include "common/util.h"
#include "common/progress.h"

using namespace hierslam;
namespace fs = std::filesystem;

namespace {

// First Ctrl-C (or SIGTERM): say so at once and ask the run to stop within the current
// iteration (interrupt.h); it then writes the checkpoint of the last completed frame. A second
// one exits at once: the checkpoint on disk is the previous one (checkpoints are written to a
// temporary name and renamed, so none is ever half written).
volatile std::sig_atomic_t g_signals = 0;
void on_signal(int) {
  if (g_signals++ > 0) {
    constexpr char kNow[] = "\nhierslam_run: second interrupt, exiting now (the last checkpoint stays)\n";
    (void)!::write(STDERR_FILENO, kNow, sizeof kNow - 1);
    std::_Exit(130);
  }
  request_interrupt();
  constexpr char kSoon[] =
      "\nhierslam_run: interrupt: stopping within this iteration and writing a checkpoint of the last "
      "completed frame (Ctrl-C again to exit at once)\n";
  (void)!::write(STDERR_FILENO, kSoon, sizeof kSoon - 1);
}

std::string absolute_path(const std::string& p) {
  return p.empty() ? p : fs::absolute(p).lexically_normal().string();
}

// A folder hierslam_run may clear for --overwrite: its own output (run.json) or empty.
bool is_run_folder(const fs::path& dir) { return fs::exists(dir / "run.json"); }
bool is_empty_folder(const fs::path& dir) { return fs::is_directory(dir) && fs::is_empty(dir); }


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
  if (m.values.count("mapping_in_view_fraction"))
    std::printf("  %-26s %12.1f %% of the map\n", "mapping in view", 100 * m.values.at("mapping_in_view_fraction"));
  row("time", "seconds_per_frame", "s / frame", "%.2f");
  row("render", "render_fps", "FPS", "%.1f");
  row("tracking failures", "tracking_failures", "frames", "%.0f");
  row("peak memory", "peak_rss_mb", "MB", "%.0f");
  row("mIoU", "miou_pct", "%", "%.2f");
  for (size_t l = 0; l < m.miou_levels_pct.size(); ++l)
    if (l < m.miou_levels_greedy_pct.size())
      std::printf("  %-26s %12.2f %%   (greedy %.2f %%)\n", ("mIoU level " + std::to_string(l)).c_str(),
                  m.miou_levels_pct[l], m.miou_levels_greedy_pct[l]);
    else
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
  args.option("--max-frames", "N", "use at most N frames (-1: all)", "-1");
  args.option("--stride", "S", "use every S-th frame", "1");
  args.option("--backend", "NAME", "rasterizer: cpu, vulkan, vulkan:<device> or auto", "cpu");
  args.option("--semantic", "MODE", "none, flat or hier", "none");
  args.option("--tree", "FILE", "class tree for --semantic flat|hier");
  args.option("--decode", "NAME",
              "hier: decode each level as the best path, the best path with F's scores at the leaves, "
              "or greedy top down (path, path_head, greedy)", "path_head");
  args.option("--resume", "DIR", "continue the interrupted run in DIR (with every setting it saved)");
  args.flag("--overwrite", "clear a non-empty --out folder of an earlier run first");
  args.flag("--quiet", "no progress line");
  args.flag("--live-map", "after every mapping step, write the map so far to <out>/map_live.ply (replaced "
            "atomically; removed at the end), for hierslam-view --live");
  args.parse(argc, argv);

  bool created_out = false;  // this invocation made the --out folder (removed again if nothing ran)
  fs::path out_dir;
  try {
    RunOptions options;
    nlohmann::json run_args;
    if (args.has("--resume")) {
      options.out_dir = args.get("--resume");
      options.resume = true;
      if (args.has("--out") || args.get_switch("--overwrite"))
        args.fail("--resume continues the run in its own folder: --out and --overwrite do not apply");
      const fs::path saved = fs::path(options.out_dir) / "run.json";
      std::ifstream in(saved);
      if (!in) throw Error(saved.string() + ": not found; is " + options.out_dir + " a hierslam_run output folder?");
      run_args = nlohmann::json::parse(in, nullptr, false);
      if (run_args.is_discarded() || !run_args.is_object()) throw Error(saved.string() + ": not valid JSON");
    }
    // A setting: the flag, else (resuming) what the run saved, else the default. Resuming with a
    // flag that differs from the saved setting is refused: the run would not continue the same way.
    const auto saved_text = [&](const char* key) -> std::optional<std::string> {
      if (!run_args.contains(key)) return std::nullopt;
      if (!run_args[key].is_string())
        throw Error((fs::path(options.out_dir) / "run.json").string() + ": \"" + key + "\" is not a string");
      return run_args[key].get<std::string>();
    };
    const auto pick = [&](const char* flag, const char* key, const std::string& fallback) {
      const std::optional<std::string> saved = saved_text(key);
      if (args.has(flag)) {
        if (saved && args.get(flag) != *saved && absolute_path(args.get(flag)) != *saved)
          args.fail(std::string(flag) + " " + args.get(flag) + " differs from the resumed run's '" + *saved +
                    "' (run.json); a resumed run keeps its settings");
        return args.get(flag);
      }
      return saved ? *saved : fallback;
    };
    const auto pick_int = [&](const char* flag, const char* key, long min, long max) {
      if (run_args.contains(key)) {
        if (!run_args[key].is_number_integer())
          throw Error((fs::path(options.out_dir) / "run.json").string() + ": \"" + key + "\" is not an integer");
        const long saved = run_args[key].get<long>();
        if (args.has(flag) && args.get_int(flag, min, max) != saved)
          args.fail(std::string(flag) + " " + args.get(flag) + " differs from the resumed run's " +
                    std::to_string(saved) + " (run.json); a resumed run keeps its settings");
        return saved;
      }
      return args.get_int(flag, min, max);
    };
    const std::string kind = pick("--dataset", "dataset", "");
    const std::string seq = pick("--seq", "seq", "");
    if (kind.empty() || seq.empty()) args.fail("--dataset and --seq are required (or --resume DIR)");
    const std::string root = pick("--data-root", "data_root", "data/" + kind);
    // The resumed run's config is the copy in its folder (the original may have changed since).
    const std::string config_path =
        options.resume ? (args.has("--config") ? args.get("--config") : (fs::path(options.out_dir) / "config.json").string())
                       : (args.has("--config") ? args.get("--config") : "configs/" + kind + ".json");
    const std::string semantic = pick("--semantic", "semantic", "none");
    if (semantic != "none" && semantic != "flat" && semantic != "hier")
      args.fail("--semantic must be none, flat or hier, got '" + semantic + "'");
    options.semantic_mode = semantic;
    if (semantic != "none") {
      options.tree_path = pick("--tree", "tree", "data/trees/" + kind + ".json");
      if (!fs::exists(options.tree_path))
        throw Error("--semantic " + semantic + " needs a class tree: " + options.tree_path +
                    (args.has("--tree") ? " does not exist" : " does not exist; give one with --tree FILE"));
    } else if (args.has("--tree")) {
      std::fprintf(stderr, "hierslam_run: warning: --tree %s is ignored without --semantic flat|hier\n",
                   args.get("--tree").c_str());
    }
    // Runs saved before --decode existed decoded greedily.
    const std::string decode = pick("--decode", "decode", run_args.empty() ? "path_head" : "greedy");
    try {
      options.decoder = tree_decoder(decode);  // the library's list of decoders
    } catch (const Error& e) {
      args.fail(std::string("--decode: ") + e.what());
    }
    options.backend = pick("--backend", "backend", "cpu");
    if (options.backend == "auto") {
      // Decide here, so that the log, the metrics and a resumed run name the backend used.
      std::string note;
      options.backend = resolve_backend("auto", &note);
      if (!note.empty()) std::fprintf(stderr, "hierslam_run: %s\n", note.c_str());
    }
    if (!options.resume)
      options.out_dir = args.has("--out") ? args.get("--out")
                                          : "runs/" + kind + "-" + seq + "-" + cli::timestamp_now();
    out_dir = options.out_dir;

    const SlamConfig config = load_slam_config(config_path);
    DatasetOptions dopts;
    dopts.downscale = config.downscale;
    dopts.crop_edge = config.crop_edge;
    dopts.max_frames = int(pick_int("--max-frames", "max_frames", -1, INT_MAX));
    if (dopts.max_frames == 0 || dopts.max_frames < -1)
      args.fail("--max-frames must be -1 (all frames) or at least 1, got " + std::to_string(dopts.max_frames));
    dopts.stride = int(pick_int("--stride", "stride", 1, 1000000));
    dopts.load_labels = semantic != "none";
    const auto dataset = open_dataset(kind, root, seq, dopts);
    for (const std::string& note : dataset->notes()) std::fprintf(stderr, "hierslam_run: note: %s\n", note.c_str());

    // An earlier run's folder is never overwritten by accident.
    if (!options.resume && fs::exists(out_dir) && !is_empty_folder(out_dir)) {
      if (!args.get_switch("--overwrite"))
        throw Error(out_dir.string() + " exists and is not empty (an earlier run?): pass --overwrite to clear it "
                    "first, --resume " + out_dir.string() + " to continue an interrupted run, or another --out");
      if (!is_run_folder(out_dir))
        throw Error(out_dir.string() + " is not a hierslam_run output folder (no run.json): --overwrite "
                    "clears only those; choose another --out");
      fs::remove_all(out_dir);
      std::fprintf(stderr, "hierslam_run: --overwrite: cleared %s\n", out_dir.string().c_str());
    }
    created_out = !options.resume && !fs::exists(out_dir);
    fs::create_directories(out_dir);
    if (!options.resume) {
      // Absolute paths, so that --resume works from any folder.
      nlohmann::json saved = {{"dataset", kind}, {"seq", seq}, {"data_root", absolute_path(root)},
                              {"config", absolute_path(config_path)}, {"max_frames", dopts.max_frames},
                              {"stride", dopts.stride}, {"backend", options.backend},
                              {"semantic", semantic}, {"tree", absolute_path(options.tree_path)}, {"decode", decode}};
      std::ofstream(out_dir / "run.json") << saved.dump(2) << "\n";
    }
    const Intrinsics K = dataset->intrinsics();
    std::printf("hierslam_run: %s %s, %zu frames of %dx%d, config %s, tracker %s, backend %s, out %s\n",
                kind.c_str(), dataset->path().c_str(), dataset->size(), K.width, K.height,
                config_path.c_str(), config.tracking.optimizer.c_str(), options.backend.c_str(),
                options.out_dir.c_str());
    std::fflush(stdout);

    cli::Progress progress("frame", dataset->size());
    const bool quiet = args.get_switch("--quiet");
    options.live_map = args.get_switch("--live-map");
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
    options.should_stop = [] { return interrupt_requested(); };

    const RunMetrics metrics = run_slam(*dataset, config, options);
    if (metrics.stopped) return 130;
    print_metrics(metrics);
    std::printf("\nwritten: %s/{traj_est.txt,traj_gt.txt,metrics.json,map.ply,trajectory.png,renders/}\n",
                options.out_dir.c_str());
  } catch (const std::exception& e) {
    std::cerr << "hierslam_run: " << e.what() << "\n";
    // A run refused before it computed anything (no checkpoint yet) leaves no folder behind.
    std::error_code ec;
    if (created_out && !fs::exists(out_dir / "checkpoints" / "latest.bin", ec)) fs::remove_all(out_dir, ec);
    return 1;
  }
  return 0;
}
