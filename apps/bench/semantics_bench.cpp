// hierslam_bench semantics: the cost of the semantic modes, measured in one process so that the
// ratios compare like with like on a shared machine. For each repetition and each mode (none,
// flat, hier; --modes picks some), a fresh SlamSystem seeds its map from frame 0 of a generated room,
// runs one mapping step of --iterations iterations, then tracks frame 1. Reports medians per
// mode and the ratios the semantics issue targets.
#include "bench/semantics_bench.h"

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>
#include <hierslam/semantics.h>
#include <hierslam/slam.h>
#include <hierslam/synth.h>

#include "bench/step_options.h"
#include "common/cli.h"
#include "common/util.h"

namespace hierslam::bench {
namespace {

struct ModeTimes {
  std::vector<double> mapping_ms, tracking_ms;
  int dims = 0;
  size_t gaussians = 0, semantic_bytes = 0;
};

}  // namespace

int run_semantics_bench(int argc, char** argv) {
  cli::Parser args("hierslam_bench semantics",
                   "Times a mapping step and a tracking step with semantics off, flat and "
                   "hierarchical on the same generated frames; prints one JSON line per mode and "
                   "one with the ratios.");
  args.command({"semantics"}, "semantics: time the semantic modes");
  add_step_options(args);
  args.option("--tree", "FILE", "class tree (hier; flat takes its leaves)", "data/trees/replica.json");
  args.option("--modes", "LIST", "comma-separated modes to time, of none, flat and hier", "none,flat,hier");
  args.option("--semantic-pixels", "N",
              "semantic loss pixels per iteration (mapping.semantic_pixels; -1: the config's)", "-1");
  args.option("--semantic-every", "N",
              "the semantic loss on every N-th mapping iteration (mapping.semantic_every; 0: the config's)", "0");
  args.parse(argc, argv);
  const StepOptions o = read_step_options(args);
  const long long semantic_pixels = args.get_int("--semantic-pixels");
  if (semantic_pixels < -1 || semantic_pixels > (1 << 30)) args.fail("--semantic-pixels must be -1 or in 0..2^30");
  const long long semantic_every = args.get_int("--semantic-every");
  if (semantic_every < 0 || semantic_every > 100000) args.fail("--semantic-every must be in 0..100000");
  const int W = o.width, H = o.height, iterations = o.iterations, repeat = o.repeat;

  try {
    const ClassTree tree = ClassTree::load(args.get("--tree"));
    const ClassTree flat = ClassTree::flat(tree.class_list(), tree.name() + "-flat");
    SlamConfig config = load_slam_config(o.config);
    config.mapping.first_frame_iterations = iterations;
    if (semantic_pixels >= 0) config.mapping.semantic_pixels = int(semantic_pixels);
    if (semantic_every > 0) config.mapping.semantic_every = int(semantic_every);

    SynthOptions so;
    so.width = W, so.height = H, so.frames = 30, so.seed = o.seed;
    so.classes = tree.class_list();
    const SynthScene scene(so);
    const Frame first = scene.frame(0), second = scene.frame(1);

    std::vector<std::string> modes;
    {
      std::stringstream list(args.get("--modes"));
      for (std::string m; std::getline(list, m, ',');) {
        if (m != "none" && m != "flat" && m != "hier") args.fail("--modes: unknown mode '" + m + "' (none, flat, hier)");
        modes.push_back(m);
      }
      if (modes.empty()) args.fail("--modes: no mode given");
    }
    std::map<std::string, ModeTimes> times;
    for (int r = 0; r < repeat; ++r) {
      for (const std::string& mode : modes) {
        const ClassTree* semantic_tree = mode == "flat" ? &flat : mode == "hier" ? &tree : nullptr;
        SlamSystem slam(config, scene.intrinsics(), make_cpu_rasterizer(), 0, semantic_tree);
        slam.track(first);
        const FrameReport mapped = slam.map_step();
        const FrameReport tracked = slam.track(second);
        ModeTimes& t = times[mode];
        t.mapping_ms.push_back(1000.0 * mapped.mapping_seconds / std::max(1, mapped.mapping_iterations));
        t.tracking_ms.push_back(1000.0 * tracked.tracking.seconds / std::max(1, tracked.tracking.iterations));
        t.dims = slam.map().semantic_dims();
        t.gaussians = slam.map().size();
        t.semantic_bytes = slam.map().semantic_bytes();
        if (slam.semantics()) t.semantic_bytes += slam.semantics()->head().state_bytes();  // as metrics.json
        std::fprintf(stderr, "[bench] repetition %d/%d, %s: mapping %.1f ms/iter, tracking %.1f ms/iter\n",
                     r + 1, repeat, mode.c_str(), t.mapping_ms.back(), t.tracking_ms.back());
      }
    }
    for (const std::string& mode : modes) {
      const ModeTimes& t = times[mode];
      std::printf("{\"mode\": \"%s\", \"semantic_dims\": %d, \"classes\": %zu, \"gaussians\": %zu, "
                  "\"pixels\": %d, \"semantic_pixels\": %d, \"semantic_every\": %d, \"mapping_ms_per_iter\": %.2f, "
                  "\"tracking_ms_per_iter\": %.2f, \"semantic_bytes\": %zu, \"threads\": %d, \"repeat\": %d}\n",
                  mode.c_str(), t.dims, tree.classes().size(), t.gaussians, W * H, config.mapping.semantic_pixels,
                  config.mapping.semantic_every, cli::median(t.mapping_ms), cli::median(t.tracking_ms),
                  t.semantic_bytes,
                  omp_get_max_threads(), repeat);
    }
    const auto med = [&](const std::string& m, bool mapping) {
      const ModeTimes& t = times[m];  // NaN (printed nan) for a mode not timed
      if (t.mapping_ms.empty()) return std::nan("");
      return cli::median(mapping ? t.mapping_ms : t.tracking_ms);
    };
    // A ratio with a mode not timed is JSON's null.
    const auto ratio = [](double x) {
      char text[32];
      if (std::isnan(x)) return std::string("null");
      std::snprintf(text, sizeof text, "%.3f", x);
      return std::string(text);
    };
    const double storage = times["flat"].semantic_bytes && times["hier"].semantic_bytes
                               ? double(times["hier"].semantic_bytes) / double(times["flat"].semantic_bytes)
                               : std::nan("");
    std::printf("{\"hier_over_flat_mapping\": %s, \"hier_over_none_mapping\": %s, \"hier_over_flat_storage\": %s, "
                "\"hier_over_none_tracking\": %s, \"flat_over_none_tracking\": %s}\n",
                ratio(med("hier", true) / med("flat", true)).c_str(), ratio(med("hier", true) / med("none", true)).c_str(),
                ratio(storage).c_str(), ratio(med("hier", false) / med("none", false)).c_str(),
                ratio(med("flat", false) / med("none", false)).c_str());
  } catch (const std::exception& e) {
    std::cerr << "hierslam_bench semantics: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace hierslam::bench
