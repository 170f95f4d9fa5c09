// hierslam_render: seeds a map from a dataset's first frame (one Gaussian per valid pixel, at
// its ground-truth pose) and renders every frame from its ground-truth pose: a check of the
// data, the intrinsics and the rasterizer that needs no tracking. Prints per-frame figures and
// a summary, and writes side-by-side panels (input | render | input depth | render depth).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <vector>

#include <hierslam/dataset.h>
#include <hierslam/error.h>
#include <hierslam/evaluation.h>
#include <hierslam/map_init.h>
#include <hierslam/rasterizer.h>
#include <hierslam/visualization.h>

#include "common/cli.h"
#include "common/util.h"
#include "common/progress.h"

using namespace hierslam;
namespace fs = std::filesystem;

namespace {



}  // namespace

int main(int argc, char** argv) {
  cli::Parser args("hierslam_render",
                   "Renders every frame of a dataset from a map seeded at its first frame.");
  args.option("--dataset", "KIND", "replica, scannet, tum or icl", "", true);
  args.option("--seq", "NAME", "sequence folder", "", true);
  args.option("--data-root", "DIR", "folder holding the sequence (default: data/<dataset>)");
  args.option("--out", "DIR", "output folder (default: runs/render-<dataset>-<seq>-<time>)");
  args.option("--max-frames", "N", "use at most N frames", "-1");
  args.option("--stride", "S", "use every S-th frame", "1");
  args.option("--downscale", "F", "resize the frames by F", "1");
  args.option("--eval-every", "E", "write panels for frame 0 and every t with (t+1) % E == 0", "5");
  args.option("--threads", "T", "CPU threads (default: all)", "0");
  args.option("--backend", "NAME", "rasterizer: cpu, vulkan, vulkan:<device> or auto", "cpu");
  args.parse(argc, argv);

  const std::string kind = args.get("--dataset"), seq = args.get("--seq");
  const std::string root = args.has("--data-root") ? args.get("--data-root") : "data/" + kind;
  const std::string out = args.has("--out") ? args.get("--out")
                                            : "runs/render-" + kind + "-" + seq + "-" + cli::timestamp_now();
  DatasetOptions opts;
  opts.max_frames = int(args.get_int("--max-frames"));
  opts.stride = int(args.get_int("--stride"));
  opts.downscale = args.get_double("--downscale");
  const long eval_every = args.get_int("--eval-every");
  if (eval_every < 1) args.fail("--eval-every must be at least 1");
  RasterSettings settings;
  settings.threads = int(args.get_int("--threads"));
  if (settings.threads <= 0) settings.threads = omp_get_max_threads();

  try {
    const auto dataset = open_dataset(kind, root, seq, opts);
    if (dataset->size() == 0) throw Error(dataset->path() + ": the sequence has no frames");
    fs::create_directories(fs::path(out) / "renders");
    const Intrinsics K = dataset->intrinsics();
    std::printf("hierslam_render: %s %s, %zu frames, %dx%d, fx %.1f fy %.1f cx %.1f cy %.1f, %d threads\n",
                kind.c_str(), dataset->path().c_str(), dataset->size(), K.width, K.height, K.fx,
                K.fy, K.cx, K.cy, settings.threads);

    const Frame first = dataset->load(0);
    const Mat4 world_from_first = first.gt_camera_to_world.value_or(Mat4::Identity());
    GaussianMap map(0);
    add_gaussians_from_depth(map, first.color, first.depth, first.intrinsics, world_from_first);
    float max_depth = 0.f;
    for (float d : first.depth.data) max_depth = std::max(max_depth, d);
    std::printf("map: %zu Gaussians from frame 0 (%.1f MB)\n", map.size(), map.parameter_bytes() / 1e6);

    std::string note;
    auto raster = make_rasterizer(args.get("--backend"), &note);
    if (!note.empty()) std::fprintf(stderr, "hierslam_render: %s\n", note.c_str());
    std::vector<double> psnrs, depth_l1s, render_ms;
    size_t skipped = 0, unscorable = 0;
    cli::Progress progress("rendering", dataset->size());
    std::ofstream table(fs::path(out) / "frames.csv");
    table << "frame,psnr_db,depth_l1_cm,render_ms,visible,pairs\n";
    for (size_t i = 0; i < dataset->size(); ++i) {
      const Frame f = dataset->load(i);
      if (!f.gt_camera_to_world) {
        ++skipped;
        progress.update(i + 1, "no ground-truth pose: skipped");
        continue;
      }
      Camera cam{f.intrinsics, se3_inverse(*f.gt_camera_to_world)};
      const auto t0 = std::chrono::steady_clock::now();
      const RenderResult r = raster->forward(map, cam, settings);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

      if (const std::string why = unscorable_reason(r.depth, f.depth); !why.empty()) {
        ++unscorable;
        std::fprintf(stderr, "\nhierslam_render: frame %zu not scored: %s\n", i, why.c_str());
        table << i << ",,," << ms << "," << r.stats.visible << "," << r.stats.pairs << "\n";
        progress.update(i + 1, "not scored: " + why);
        continue;
      }
      ImageF rendered = r.color, observed = f.color;
      zero_invalid_depth(rendered, f.depth);
      zero_invalid_depth(observed, f.depth);
      const double p = psnr(rendered, observed);
      const double dl1 = depth_l1(r.depth, f.depth);
      psnrs.push_back(p), depth_l1s.push_back(dl1), render_ms.push_back(ms);
      table << i << "," << p << "," << dl1 * 100 << "," << ms << "," << r.stats.visible << ","
            << r.stats.pairs << "\n";
      if (is_eval_frame(i, size_t(eval_every))) {
        char name[64];
        std::snprintf(name, sizeof name, "frame%06zu.png", i);
        save_panel_png((fs::path(out) / "renders" / name).string(),
                       {f.color, r.color, colorize_depth(f.depth, max_depth),
                        colorize_depth(r.depth, max_depth)},
                       {"input", "render", "input depth", "render depth"});
      }
      char status[96];
      std::snprintf(status, sizeof status, "PSNR %.2f dB, depth L1 %.2f cm, %.0f ms", p, dl1 * 100, ms);
      progress.update(i + 1, status);
    }

    const auto mean = [](const std::vector<double>& v) {
      double s = 0;
      for (double x : v) s += std::isfinite(x) ? x : 0;
      return v.empty() ? 0.0 : s / double(v.size());
    };
    std::printf("\n%-28s %s\n", "frames rendered", std::to_string(psnrs.size()).c_str());
    if (skipped) std::printf("%-28s %zu (no ground-truth pose)\n", "frames skipped", skipped);
    if (unscorable) std::printf("%-28s %zu (no valid depth, or the render covers none of it)\n", "frames not scored", unscorable);
    std::printf("%-28s %zu\n", "gaussians", map.size());
    std::printf("%-28s %.2f dB (frames after 0 show what one frame's map cannot)\n", "PSNR mean",
                mean(std::vector<double>(psnrs.begin() + std::min<size_t>(1, psnrs.size()), psnrs.end())));
    std::printf("%-28s %.2f dB\n", "PSNR frame 0", psnrs.empty() ? 0.0 : psnrs.front());
    std::printf("%-28s %.3f cm\n", "depth L1 mean", 100 * mean(depth_l1s));
    std::printf("%-28s %.1f ms (%.0f FPS)\n", "render median", cli::median(render_ms), 1000.0 / cli::median(render_ms));
    std::printf("%-28s %s\n", "written", out.c_str());
  } catch (const std::exception& e) {
    std::cerr << "hierslam_render: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
