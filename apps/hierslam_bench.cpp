// hierslam_bench raster: times the rasterizer's forward and backward passes on the first-frame
// map of a generated room (one Gaussian per valid pixel) seen from a nearby pose, or on a saved
// map. Prints one JSON object per line, one line per backend (keys in the README).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/map_init.h>
#include <hierslam/map_io.h>
#include <hierslam/rasterizer.h>
#include <hierslam/synth.h>

#include "bench/loops_bench.h"
#include "bench/semantics_bench.h"
#include "bench/soak_bench.h"
#include "common/cli.h"
#include "common/util.h"

using namespace hierslam;

namespace {


// Camera-to-world from "tx ty tz qx qy qz qw" (the TUM convention).
Mat4 pose_from_tum(const std::string& text, const cli::Parser& args) {
  std::istringstream in(text);
  double v[7];
  for (double& x : v)
    if (!(in >> x)) args.fail("--pose needs 7 numbers \"tx ty tz qx qy qz qw\", got '" + text + "'");
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (q.norm() < 1e-9) args.fail("--pose: the quaternion is zero");
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "semantics") return bench::run_semantics_bench(argc, argv);
  if (argc > 1 && std::string(argv[1]) == "loops") return bench::run_loops_bench(argc, argv);
  if (argc > 1 && std::string(argv[1]) == "soak") return bench::run_soak_bench(argc, argv);
  cli::Parser args("hierslam_bench", "Benchmarks of the engine.");
  args.command({"raster", "semantics", "loops", "soak"},
               "raster: time the rasterizer's forward and backward passes; semantics: the cost "
               "of the semantic modes (hierslam_bench semantics --help); loops: a mapping and a "
               "tracking iteration per backend and loop (hierslam_bench loops --help); soak: peak memory "
               "over a long sequence with a keyframe budget (hierslam_bench soak --help)");
  args.option("--width", "W", "image width", "1200");
  args.option("--height", "H", "image height", "680");
  args.flag("--synthetic", "first-frame map of a generated room (the default)");
  args.option("--scene", "MAP.ply", "time a saved map instead (see --pose)");
  args.option("--pose", "\"tx ty tz qx qy qz qw\"",
              "camera-to-world pose for --scene (default: identity)");
  args.option("--semantic-dims", "D", "semantic channels (synthetic maps; a saved map has its own)", "0");
  args.option("--semantic-pixels", "N",
              "semantic channels blended on about N random pixels (RasterSettings::semantic_pixels; 0: all)", "0");
  args.option("--backend", "LIST", "backends to time, comma separated: cpu, vulkan, vulkan:<device>, auto", "cpu");
  args.option("--simd", "LIST", "cpu backend: SIMD variants of the blends to time, comma separated "
              "(avx512, avx2, sse2; default: the one in use)", "");
  args.option("--repeat", "R", "timed repetitions (medians are reported)", "5");
  args.option("--threads", "T", "CPU threads (default: all)", "0");
  args.option("--seed", "S", "seed of the generated room", "1");
  args.parse(argc, argv);

  const int W = int(args.get_int("--width")), H = int(args.get_int("--height"));
  const int D = int(args.get_int("--semantic-dims"));
  const int repeat = int(args.get_int("--repeat"));
  int threads = int(args.get_int("--threads"));
  if (W < 16 || H < 16 || W > 16384 || H > 16384) args.fail("--width/--height must be in 16..16384");
  if (D < 0 || D > 4096) args.fail("--semantic-dims must be in 0..4096");
  const long long semantic_pixels = args.get_int("--semantic-pixels");
  if (semantic_pixels < 0 || semantic_pixels > (1 << 30)) args.fail("--semantic-pixels must be in 0..2^30");
  if (repeat < 1) args.fail("--repeat must be at least 1");
  if (threads <= 0) threads = omp_get_max_threads();
  if (args.has("--scene") && args.has("--synthetic")) args.fail("--scene and --synthetic exclude each other");

  try {
    GaussianMap map(D);
    Camera camera;
    if (args.has("--scene")) {
      map = load_map_ply(args.get("--scene"));
      camera.intrinsics = {W / 2.0, W / 2.0, (W - 1) / 2.0, (H - 1) / 2.0, W, H};
      const Mat4 c2w = args.has("--pose") ? pose_from_tum(args.get("--pose"), args) : Mat4::Identity();
      camera.world_to_camera = se3_inverse(c2w);
    } else {
      SynthOptions so;
      so.width = W, so.height = H, so.frames = 30, so.seed = uint64_t(args.get_int("--seed"));
      SynthScene scene(so);
      const SynthView first = scene.render(0);
      add_gaussians_from_depth(map, first.color, first.depth, scene.intrinsics(),
                               first.camera_to_world, nullptr, so.seed);
      // A nearby pose: the trajectory a few frames later.
      camera.intrinsics = scene.intrinsics();
      camera.world_to_camera = se3_inverse(scene.camera_to_world(3));
    }

    RasterSettings settings;
    settings.threads = threads;
    settings.semantic_pixels.pixels = int(semantic_pixels);
    // One run per (backend, SIMD variant): the variants are the cpu backend's only.
    std::vector<std::pair<std::string, std::string>> runs;
    const std::vector<std::string> simd =
        args.get("--simd").empty() ? std::vector<std::string>{cpu_simd_variant()} : cli::split(args.get("--simd"));
    for (const std::string& backend : cli::split(args.get("--backend"))) {
      if (resolve_backend(backend) == "cpu")
        for (const std::string& v : simd) runs.emplace_back(backend, v);
      else
        runs.emplace_back(backend, "");
    }
    for (const auto& [backend, variant] : runs) {
      if (!variant.empty()) set_cpu_simd_variant(variant);
      std::string note;
      auto raster = make_rasterizer(backend, &note);
      if (!note.empty()) std::fprintf(stderr, "hierslam_bench: %s\n", note.c_str());
      RenderGradInput grad;
      grad.color = ImageF(W, H, 3, 1.f);
      grad.depth = ImageF(W, H, 1, 1.f);
      grad.silhouette = ImageF(W, H, 1, 1.f);
      if (map.semantic_dims()) grad.semantics = ImageF(W, H, map.semantic_dims(), 1.f);

      std::vector<double> fwd_ms, bwd_ms, project_ms, sort_ms, blend_ms, bblend_ms, bproject_ms;
      RasterStats stats;
      for (int r = 0; r < repeat + 1; ++r) {  // the first run warms caches and is not counted
        using Clock = std::chrono::steady_clock;
        const auto t0 = Clock::now();
        const RenderResult out = raster->forward(map, camera, settings);
        const auto t1 = Clock::now();
        const MapGradients g = raster->backward(map, camera, settings, out, grad);
        const auto t2 = Clock::now();
        if (r == 0) continue;
        stats = out.stats;
        fwd_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        bwd_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
        project_ms.push_back(out.stats.project_ms);
        sort_ms.push_back(out.stats.sort_ms);
        blend_ms.push_back(out.stats.blend_ms);
        bblend_ms.push_back(g.blend_ms);
        bproject_ms.push_back(g.project_ms);
      }
      const double f = cli::median(fwd_ms);
      std::printf(
          "{\"backend\": \"%s\", \"simd\": \"%s\", \"threads\": %d, \"gaussians\": %zu, \"pixels\": %d, "
          "\"semantic_dims\": %d, \"semantic_pixels\": %d, \"intersections\": %zu, \"pairs\": %zu, \"forward_ms\": %.3f, "
          "\"backward_ms\": %.3f, \"pairs_per_s\": %.4g, \"project_ms\": %.3f, \"sort_ms\": %.3f, "
          "\"blend_ms\": %.3f, \"backward_blend_ms\": %.3f, \"backward_project_ms\": %.3f, "
          "\"repeat\": %d}\n",
          raster->name().c_str(), variant.c_str(), threads, map.size(), W * H, map.semantic_dims(), settings.semantic_pixels.pixels, stats.intersections,
          stats.pairs, f, cli::median(bwd_ms), double(stats.pairs) / (f / 1000.0), cli::median(project_ms),
          cli::median(sort_ms), cli::median(blend_ms), cli::median(bblend_ms), cli::median(bproject_ms), repeat);
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::cerr << "hierslam_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
