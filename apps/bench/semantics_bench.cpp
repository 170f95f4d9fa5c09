// hierslam_bench semantics: the cost of the semantic modes, measured in one process so that the
// ratios compare like with like on a shared machine. For each repetition and each mode (none,
// flat, hier, interleaved), a fresh SlamSystem seeds its map from frame 0 of a generated room,
// runs one mapping step of --iterations iterations, then tracks frame 1. Reports medians per
// mode and the ratios the semantics issue targets.
#include "bench/semantics_bench.h"

#include <omp.h>

#include <cstdio>
#include <iostream>
#include <map>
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
  args.parse(argc, argv);
  const StepOptions o = read_step_options(args);
  const int W = o.width, H = o.height, iterations = o.iterations, repeat = o.repeat;

  try {
    const ClassTree tree = ClassTree::load(args.get("--tree"));
    const ClassTree flat = ClassTree::flat(tree.class_list(), tree.name() + "-flat");
    SlamConfig config = load_slam_config(o.config);
    config.mapping.first_frame_iterations = iterations;

    SynthOptions so;
    so.width = W, so.height = H, so.frames = 30, so.seed = o.seed;
    so.classes = tree.class_list();
    const SynthScene scene(so);
    const Frame first = scene.frame(0), second = scene.frame(1);

    const std::vector<std::string> modes = {"none", "flat", "hier"};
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
                  "\"pixels\": %d, \"mapping_ms_per_iter\": %.2f, \"tracking_ms_per_iter\": %.2f, "
                  "\"semantic_bytes\": %zu, \"threads\": %d, \"repeat\": %d}\n",
                  mode.c_str(), t.dims, tree.classes().size(), t.gaussians, W * H,
                  cli::median(t.mapping_ms), cli::median(t.tracking_ms), t.semantic_bytes,
                  omp_get_max_threads(), repeat);
    }
    const auto med = [&](const std::string& m, bool mapping) {
      return cli::median(mapping ? times[m].mapping_ms : times[m].tracking_ms);
    };
    std::printf("{\"hier_over_flat_mapping\": %.3f, \"hier_over_flat_storage\": %.3f, "
                "\"hier_over_none_tracking\": %.3f, \"flat_over_none_tracking\": %.3f}\n",
                med("hier", true) / med("flat", true),
                double(times["hier"].semantic_bytes) / double(std::max<size_t>(1, times["flat"].semantic_bytes)),
                med("hier", false) / med("none", false), med("flat", false) / med("none", false));
  } catch (const std::exception& e) {
    std::cerr << "hierslam_bench semantics: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace hierslam::bench
