// hierslam_bench loops: the cost of a mapping and a tracking iteration per backend and loop,
// measured in one process so that ratios compare like with like on a shared machine. For each
// repetition and each variant (interleaved), a fresh SlamSystem seeds its map from frame 0 of a
// generated room, runs one mapping step of --iterations iterations, then tracks frame 1.
// Variants: each backend of --backend with its own loops (the device map optimizer and pose
// objective for Vulkan), and for Vulkan also the host loops (HIERSLAM_HOST_LOOPS=1: the device
// renders and differentiates, the host computes the losses and runs Adam, the images and
// gradients cross over every iteration).
#include "bench/loops_bench.h"

#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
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

struct Variant {
  std::string backend;
  bool host_loop;
  std::string label() const { return backend + (host_loop ? " host-loop" : ""); }
};

}  // namespace

int run_loops_bench(int argc, char** argv) {
  cli::Parser args("hierslam_bench loops",
                   "Times a mapping step (seeded from frame 0 of a generated room) and the "
                   "tracking of frame 1 per backend; for Vulkan both the device loops and the host "
                   "loops. Prints one JSON line per variant and one with the ratios.");
  args.command({"loops"}, "loops: time a mapping and a tracking iteration per backend");
  add_step_options(args);
  args.option("--backend", "LIST", "backends, comma separated: cpu, vulkan, vulkan:<device>, auto", "cpu,vulkan");
  args.option("--tracking-iterations", "N", "tracking iterations (the config's when 0)", "10");
  args.option("--tree", "FILE", "map with hierarchical semantics on this class tree (default: none)");
  args.parse(argc, argv);
  const StepOptions o = read_step_options(args);
  const int W = o.width, H = o.height, iterations = o.iterations, repeat = o.repeat;
  const int tracking_iterations = int(args.get_int("--tracking-iterations"));
  if (tracking_iterations < 0) args.fail("--tracking-iterations must be at least 0");

  try {
    SlamConfig config = load_slam_config(o.config);
    std::optional<ClassTree> tree;
    if (args.has("--tree")) tree = ClassTree::load(args.get("--tree"));
    config.mapping.first_frame_iterations = iterations;
    if (tracking_iterations > 0) config.tracking.iterations = tracking_iterations;
    SynthOptions so;
    so.width = W, so.height = H, so.frames = 30, so.seed = o.seed;
    if (tree) so.classes = tree->class_list();
    const SynthScene scene(so);
    const Frame first = scene.frame(0), second = scene.frame(1);

    std::vector<Variant> variants;
    for (const std::string& b : cli::split(args.get("--backend"))) {
      variants.push_back({b, false});
      if (b.rfind("vulkan", 0) == 0) variants.push_back({b, true});
    }
    if (variants.empty()) args.fail("--backend lists no backend");
    std::map<std::string, std::vector<double>> ms;
    std::map<std::string, std::string> names;
    std::map<std::string, size_t> gaussians;
    int dims = 0;
    std::map<std::string, double> transfer;  // host <-> device bytes of the mapping step (densify included)
    std::map<std::string, std::vector<double>> tracking_ms;
    std::map<std::string, double> track_transfer;  // host <-> device bytes per tracking iteration
    for (int r = 0; r < repeat; ++r) {
      for (const Variant& v : variants) {
        if (v.host_loop) setenv("HIERSLAM_HOST_LOOPS", "1", 1);
        else unsetenv("HIERSLAM_HOST_LOOPS");
        std::string note;
        SlamSystem slam(config, scene.intrinsics(), make_rasterizer(v.backend, &note), 0,
                        tree ? &*tree : nullptr);
        if (!note.empty() && r == 0) std::fprintf(stderr, "hierslam_bench: %s\n", note.c_str());
        slam.track(first);
        const uint64_t bytes_before = slam.rasterizer().transferred_bytes();
        const FrameReport mapped = slam.map_step();
        const uint64_t bytes = slam.rasterizer().transferred_bytes() - bytes_before;
        const FrameReport tracked = slam.track(second);
        const uint64_t track_bytes = slam.rasterizer().transferred_bytes() - bytes_before - bytes;
        tracking_ms[v.label()].push_back(1000.0 * tracked.tracking.seconds / std::max(1, tracked.tracking.iterations));
        track_transfer[v.label()] = double(track_bytes) / std::max(1, tracked.tracking.iterations);
        unsetenv("HIERSLAM_HOST_LOOPS");
        ms[v.label()].push_back(1000.0 * mapped.mapping_seconds / std::max(1, mapped.mapping_iterations));
        names[v.label()] = slam.rasterizer().name();
        transfer[v.label()] = double(bytes);
        gaussians[v.label()] = slam.map().size();
        dims = slam.map().semantic_dims();
        std::fprintf(stderr, "[bench] repetition %d/%d, %s: mapping %.1f ms/iter, tracking %.1f ms/iter\n",
                     r + 1, repeat, v.label().c_str(), ms[v.label()].back(), tracking_ms[v.label()].back());
      }
    }
    for (const Variant& v : variants)
      std::printf("{\"variant\": \"%s\", \"backend\": \"%s\", \"loop\": \"%s\", \"gaussians\": %zu, "
                  "\"semantic_dims\": %d, \"pixels\": %d, \"mapping_ms_per_iter\": %.2f, \"mapping_transfer_bytes_per_step\": %.0f, "
                  "\"tracking_ms_per_iter\": %.2f, \"tracking_transfer_bytes_per_iter\": %.0f, "
                  "\"iterations\": %d, \"threads\": %d, \"repeat\": %d}\n",
                  v.label().c_str(), names[v.label()].c_str(),
                  v.host_loop || names[v.label()] == "cpu" ? "host" : "device", gaussians[v.label()], dims,
                  W * H, cli::median(ms[v.label()]), transfer[v.label()], cli::median(tracking_ms[v.label()]),
                  track_transfer[v.label()], iterations, omp_get_max_threads(), repeat);
    for (const Variant& v : variants)
      if (v.host_loop) {
        const std::string device = Variant{v.backend, false}.label();
        std::printf("{\"%s_mapping_device_over_host_loop\": %.3f, \"%s_tracking_device_over_host_loop\": %.3f}\n",
                    v.backend.c_str(), cli::median(ms[device]) / cli::median(ms[v.label()]), v.backend.c_str(),
                    cli::median(tracking_ms[device]) / cli::median(tracking_ms[v.label()]));
      }
  } catch (const std::exception& e) {
    std::cerr << "hierslam_bench loops: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace hierslam::bench
