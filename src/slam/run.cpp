// A whole run: the frame loop with checkpoints, then evaluation and the output files.
#include <hierslam/error.h>
#include <hierslam/evaluation.h>
#include <hierslam/interrupt.h>
#include <hierslam/map_io.h>
#include <hierslam/run.h>
#include <hierslam/visualization.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <climits>
#include <functional>

#include <nlohmann/json.hpp>

#include "slam/run_files/frame_log.h"

namespace hierslam {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // ru_maxrss is in KiB on Linux
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Per-frame figures that the metrics sum up; saved with the checkpoint so a resumed run
// reports the whole run's timings.
struct Totals {
  double tracking_seconds = 0, mapping_seconds = 0;
  double tracking_iterations = 0, mapping_iterations = 0, tracking_renders = 0;
  double tracked_frames = 0, failures = 0, wall_seconds = 0;
  double mapping_in_view = 0, mapping_in_map = 0;  // Gaussians, summed over the mapping steps
};

nlohmann::json totals_json(const Totals& t) {
  return {{"tracking_seconds", t.tracking_seconds}, {"mapping_seconds", t.mapping_seconds},
          {"tracking_iterations", t.tracking_iterations}, {"mapping_iterations", t.mapping_iterations},
          {"tracking_renders", t.tracking_renders}, {"tracked_frames", t.tracked_frames},
          {"failures", t.failures}, {"wall_seconds", t.wall_seconds},
          {"mapping_in_view", t.mapping_in_view}, {"mapping_in_map", t.mapping_in_map}};
}

Totals totals_from(const nlohmann::json& j) {
  Totals t;
  t.tracking_seconds = j.value("tracking_seconds", 0.0);
  t.mapping_seconds = j.value("mapping_seconds", 0.0);
  t.tracking_iterations = j.value("tracking_iterations", 0.0);
  t.mapping_iterations = j.value("mapping_iterations", 0.0);
  t.tracking_renders = j.value("tracking_renders", 0.0);
  t.tracked_frames = j.value("tracked_frames", 0.0);
  t.failures = j.value("failures", 0.0);
  t.wall_seconds = j.value("wall_seconds", 0.0);
  t.mapping_in_view = j.value("mapping_in_view", 0.0);
  t.mapping_in_map = j.value("mapping_in_map", 0.0);
  return t;
}

void write_text(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw Error(path.string() + ": cannot write");
    out << text;
    if (!out) throw Error(path.string() + ": writing failed");
  }
  fs::rename(tmp, path);
}

std::vector<StampedPose> stamped(const std::vector<Mat4>& world_to_camera, const Dataset& dataset) {
  std::vector<StampedPose> out;
  for (size_t i = 0; i < world_to_camera.size(); ++i)
    out.push_back({dataset.timestamp(i), se3_inverse(world_to_camera[i])});
  return out;
}

// Label ids that are no class of the tree are ignored by the losses (semantics.h); say which,
// once each, since a wrong tree for a dataset otherwise trains on nothing without a word.
void warn_unknown_labels(const Frame& frame, const ClassTree& tree, std::set<int>& said,
                         const std::function<void(const std::string&)>& say) {
  std::set<int> fresh;
  int last_known = INT_MIN;  // label images are mostly runs of one id
  for (int id : frame.labels.data) {
    if (id == last_known || said.count(id)) continue;
    if (tree.class_index(id) >= 0) {
      last_known = id;
      continue;
    }
    fresh.insert(id);
    said.insert(id);
  }
  if (fresh.empty()) return;
  std::string ids;
  for (int id : fresh) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
  say("frame " + std::to_string(frame.index) + ": label ids " + ids + " are not classes of the tree '" +
      tree.name() + "': their pixels carry no semantic loss");
}

using Say = std::function<void(const std::string&)>;

// The trees of the semantic mode of `options`, or none without semantics.
struct SemanticTrees {
  std::optional<ClassTree> trained;  ///< what SlamSystem trains: the tree, or its flat form
  /// The tree of --tree, whose levels are where both modes are scored per level (flat mode
  /// maps its predicted classes up the tree; hier mode decodes each level's nodes).
  std::optional<ClassTree> levels;
};

SemanticTrees semantic_trees(const Dataset& dataset, const RunOptions& options) {
  if (options.semantic_mode == "none") return {};
  if (options.semantic_mode != "flat" && options.semantic_mode != "hier")
    throw Error("semantic mode '" + options.semantic_mode + "' (choose none, flat or hier)");
  if (!dataset.has_labels())
    throw Error(dataset.path() + ": semantic mode " + options.semantic_mode +
                " needs label images, and this sequence has none");
  SemanticTrees trees;
  trees.levels = ClassTree::load(options.tree_path);
  trees.trained = options.semantic_mode == "flat"
                      ? ClassTree::flat(trees.levels->class_list(), trees.levels->name() + "-flat")
                      : *trees.levels;
  return trees;
}

// The checkpoint loaded into `slam`, and the timings saved beside it.
Totals resume_from(SlamSystem& slam, const fs::path& checkpoint, const fs::path& totals_file, const Say& say) {
  if (!fs::exists(checkpoint)) throw Error(checkpoint.string() + ": no checkpoint to resume from");
  slam.load_checkpoint(checkpoint.string());
  Totals totals;
  std::ifstream tj(totals_file);
  if (tj) {
    const nlohmann::json j = nlohmann::json::parse(tj, nullptr, false);
    if (j.is_discarded() || !j.is_object())
      throw Error(totals_file.string() + ": not valid JSON (the timings saved beside the checkpoint); "
                  "delete it to resume without the first part's timings");
    try {
      totals = totals_from(j);
    } catch (const nlohmann::json::exception& e) {
      throw Error(totals_file.string() + ": a timing is not a number (" + e.what() + ")");
    }
  } else {
    say(totals_file.string() + " is missing: the timings in metrics.json will cover only the "
        "frames run from now on");
  }
  say("resumed at frame " + std::to_string(slam.frames_processed()) + " from " + checkpoint.string());
  return totals;
}

// One frame's report added to the run's totals.
void add_frame(Totals& totals, const FrameReport& report, const Say& say) {
  if (report.tracked) {
    totals.tracking_seconds += report.tracking.seconds;
    totals.tracking_iterations += report.tracking.iterations;
    totals.tracking_renders += report.tracking.renders;
    totals.tracked_frames += 1;
    if (report.tracking.failed) {
      totals.failures += 1;
      say("frame " + std::to_string(report.index) + ": tracking failed: " + report.tracking.failure);
    }
  }
  totals.mapping_seconds += report.mapping_seconds;
  totals.mapping_iterations += report.mapping_iterations;
  totals.mapping_in_view += double(report.gaussians_in_view);
  totals.mapping_in_map += double(report.gaussians_in_map);
}

// The estimated and ground-truth camera-to-world poses of every frame.
struct Trajectories {
  std::vector<Mat4> est_c2w, gt_c2w;
  std::vector<bool> gt_valid;
  std::vector<StampedPose> gt_stamped;
  bool any_gt = false;
};

Trajectories trajectories(const SlamSystem& slam, const Dataset& dataset) {
  Trajectories t;
  const auto& est = slam.trajectory();
  for (size_t i = 0; i < dataset.size(); ++i) {
    const std::optional<Mat4> gt = dataset.ground_truth(i);
    t.est_c2w.push_back(se3_inverse(est[i]));
    t.gt_valid.push_back(bool(gt));
    t.gt_c2w.push_back(gt.value_or(Mat4::Identity()));
    if (gt) t.gt_stamped.push_back({dataset.timestamp(i), *gt});
  }
  t.any_gt = !t.gt_stamped.empty();
  return t;
}

// The scores of the evaluated frames.
struct Evaluation {
  std::vector<double> psnr, ssim, ms_ssim, depth_l1, render_ms, miou;
  std::vector<std::vector<double>> miou_levels;         // [level][frame]
  std::vector<std::vector<double>> miou_levels_greedy;  // hier mode: the greedy decoder's
  size_t skipped = 0;
  bool interrupted = false;
};

// The semantic scores of one evaluated frame, and its panel (labels, prediction, each level).
void score_semantics(const Frame& f, const RenderResult& r, const SemanticTrainer& sem, const ClassTree& level_tree,
                     bool flat_mode, TreeDecoder decoder, const fs::path& panel_file, Evaluation& e) {
  const int levels = int(level_tree.levels().size());
  const ImageI32 predicted = predict_classes(sem.tree(), sem.head(), r.semantics);
  e.miou.push_back(frame_miou(f.labels, predicted));
  std::vector<ImageI32> nodes;
  if (flat_mode)
    for (int l = 0; l < levels; ++l) nodes.push_back(level_tree.level_labels(predicted, l));
  else
    nodes = predict_levels(sem.tree(), r.semantics, decoder, &sem.head());
  if (!flat_mode) {
    const std::vector<ImageI32> greedy = decoder == TreeDecoder::Greedy
                                             ? nodes : predict_levels(sem.tree(), r.semantics, TreeDecoder::Greedy);
    e.miou_levels_greedy.resize(size_t(levels));
    for (int l = 0; l < levels; ++l)
      e.miou_levels_greedy[size_t(l)].push_back(frame_miou(level_tree.level_labels(f.labels, l), greedy[size_t(l)]));
  }
  std::vector<ImageF> panel{colorize(f.labels), colorize(predicted)};
  std::vector<ImageI32> ids{f.labels, predicted};
  std::vector<std::string> labels{"labels", "prediction"};
  for (int l = 0; l < levels; ++l) {
    e.miou_levels[size_t(l)].push_back(frame_miou(level_tree.level_labels(f.labels, l), nodes[size_t(l)]));
    panel.push_back(colorize(nodes[size_t(l)]));
    ids.push_back(nodes[size_t(l)]);
    labels.push_back("level " + std::to_string(l));
  }
  save_panel_png(panel_file.string(), panel, labels);
  // The same tiles as ids (class ids, then each level's node ids), for hierslam-view's labelled
  // images: the colours of the panel cannot be mapped back to classes.
  fs::path ids_file = panel_file;
  ids_file.replace_extension();
  save_id_panel_png(ids_file.string() + "_ids.png", ids);
}

std::string frame_file(const char* pattern, size_t i) {
  char name[64];
  std::snprintf(name, sizeof name, pattern, i);
  return name;
}

// The evaluation on the reference schedule, from the final map at the estimated poses, with a
// panel per evaluated frame. Stops (interrupted = true) on Ctrl-C.
Evaluation evaluate(SlamSystem& slam, const Dataset& dataset, const SlamConfig& config, const RunOptions& options,
                    const std::optional<ClassTree>& level_tree, const fs::path& out, const Say& say) {
  Evaluation e;
  const GaussianMap& map = slam.map();
  const auto& est = slam.trajectory();
  RasterSettings plain;
  plain.render_semantics = options.semantic_mode != "none";
  const SemanticTrainer* sem = slam.semantics();
  if (sem) e.miou_levels.resize(level_tree->levels().size());
  for (size_t i = 0; i < dataset.size(); ++i) {
    if (!is_eval_frame(i, size_t(config.eval_every))) continue;
    if (interrupt_requested()) {
      e.interrupted = true;
      return e;
    }
    const Frame f = dataset.load(i);
    const auto t0 = Clock::now();
    const RenderResult r = slam.rasterizer().forward(map, Camera{f.intrinsics, est[i]}, plain);
    e.render_ms.push_back(seconds_since(t0) * 1000);
    // A frame without valid depth, or whose render misses all of it, has no score; skipping
    // it (and saying so) keeps the run's results instead of losing them to one frame.
    if (const std::string why = unscorable_reason(r.depth, f.depth); !why.empty()) {
      say("evaluation: frame " + std::to_string(i) + " skipped: " + why);
      ++e.skipped;
      continue;
    }
    ImageF rendered = r.color, observed = f.color;
    zero_invalid_depth(rendered, f.depth);
    zero_invalid_depth(observed, f.depth);
    e.psnr.push_back(std::min(100.0, psnr(rendered, observed)));  // identical images: 100 dB
    e.ssim.push_back(ssim(rendered, observed));
    e.ms_ssim.push_back(ms_ssim(rendered, observed));
    e.depth_l1.push_back(depth_l1(r.depth, f.depth));
    if (sem && !f.labels.empty())
      score_semantics(f, r, *sem, *level_tree, options.semantic_mode == "flat", options.decoder,
                      out / "renders" / frame_file("frame%06zu_semantic.png", i), e);
    // Both depths on the frame's own scale (its largest observed depth), so that a panel's
    // colours do not depend on the frames evaluated before it.
    float max_depth = 0.f;
    for (float d : f.depth.data) max_depth = std::max(max_depth, d);
    save_panel_png((out / "renders" / frame_file("frame%06zu.png", i)).string(),
                   {f.color, r.color, colorize_depth(f.depth, max_depth), colorize_depth(r.depth, max_depth)},
                   {"input " + std::to_string(i), "render", "input depth", "render depth"});
  }
  return e;
}

// Render speed with the semantic channels, over the first five poses.
double semantic_render_fps(SlamSystem& slam, const Dataset& dataset) {
  RasterSettings with_semantics;
  with_semantics.render_semantics = true;
  std::vector<double> ms;
  for (size_t k = 0; k < std::min<size_t>(5, dataset.size()); ++k) {
    const auto t0 = Clock::now();
    slam.rasterizer().forward(slam.map(), Camera{dataset.intrinsics(), slam.trajectory()[k]}, with_semantics);
    ms.push_back(seconds_since(t0) * 1000);
  }
  return 1000.0 / median(ms);
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

// metrics.json's numbers (the README's outputs table).
void fill_metrics(RunMetrics& metrics, const SlamSystem& slam, const Trajectories& t, const Evaluation& e,
                  const Totals& totals, size_t N, const fs::path& out) {
  const GaussianMap& map = slam.map();
  auto& m = metrics.values;
  m["frames"] = double(N);
  if (t.any_gt) {
    const AteResult ate = compute_ate(t.est_c2w, t.gt_c2w, t.gt_valid);
    m["ate_rmse_cm"] = ate.rmse * 100;
    m["ate_mean_cm"] = ate.mean * 100;
    m["ate_max_cm"] = ate.max * 100;
  }
  if (!e.psnr.empty()) {  // absent, not 0, when every evaluated frame was skipped
    m["psnr_db"] = mean(e.psnr);
    m["ssim"] = mean(e.ssim);
    m["ms_ssim"] = mean(e.ms_ssim);
    m["depth_l1_cm"] = mean(e.depth_l1) * 100;
  }
  m["eval_frames"] = double(e.psnr.size());
  m["eval_frames_skipped"] = double(e.skipped);
  m["num_gaussians"] = double(map.size());
  m["map_bytes"] = double(map.parameter_bytes());
  m["ply_bytes"] = double(fs::file_size(out / "map.ply"));
  m["keyframes"] = double(slam.keyframe_count());
  m["keyframe_bytes"] = double(slam.keyframe_bytes());  // in memory, within the budget
  m["keyframe_spilled_bytes"] = double(slam.keyframe_spilled_bytes());
  m["tracking_ms_per_iter"] =
      totals.tracking_iterations ? 1000 * totals.tracking_seconds / totals.tracking_iterations : 0;
  m["tracking_renders_per_frame"] =
      totals.tracked_frames ? totals.tracking_renders / totals.tracked_frames : 0;
  m["mapping_ms_per_iter"] =
      totals.mapping_iterations ? 1000 * totals.mapping_seconds / totals.mapping_iterations : 0;
  // The share of the map the mapping steps optimised (the rest was out of every window view).
  m["mapping_in_view_fraction"] = totals.mapping_in_map ? totals.mapping_in_view / totals.mapping_in_map : 0;
  m["seconds_per_frame"] = totals.wall_seconds / double(N);
  // Where a frame's time went: tracking (alignment and pose optimisation) and mapping.
  m["tracking_seconds_per_frame"] = totals.tracking_seconds / double(N);
  m["mapping_seconds_per_frame"] = totals.mapping_seconds / double(N);
  m["tracking_failures"] = totals.failures;
  m["render_fps"] = e.render_ms.empty() ? 0 : 1000.0 / median(e.render_ms);
  m["peak_rss_mb"] = peak_rss_mb();
  if (const SemanticTrainer* sem = slam.semantics()) {
    m["miou_pct"] = 100 * mean(e.miou);
    for (const auto& level : e.miou_levels) metrics.miou_levels_pct.push_back(100 * mean(level));
    for (const auto& level : e.miou_levels_greedy) metrics.miou_levels_greedy_pct.push_back(100 * mean(level));
    // Embeddings, and F with its two Adam moments (the embeddings' optimizer is re-created
    // every mapping step and is not kept).
    m["semantic_bytes"] = double(map.semantic_bytes() + sem->head().state_bytes());
  }
}

// F's weights beside the metrics, for readers of the semantic map.
void write_semantic_head(const SemanticTrainer& sem, const fs::path& out) {
  nlohmann::json head = {{"dims", sem.tree().dims()}, {"classes", nlohmann::json::array()},
                         {"weights_row_major_then_bias", sem.head().parameters()}};
  for (const auto& c : sem.tree().class_list()) head["classes"].push_back({{"id", c.id}, {"name", c.name}});
  write_text(out / "semantic_head.json", head.dump() + "\n");
}

// The top view of the estimated and ground-truth paths.
void write_trajectory_plot(const Trajectories& t, const RunMetrics& metrics, const fs::path& out) {
  std::vector<Eigen::Vector3d> est_xyz, gt_xyz;
  for (size_t i = 0; i < t.est_c2w.size(); ++i) {
    est_xyz.push_back(t.est_c2w[i].topRightCorner<3, 1>());
    if (t.gt_valid[i]) gt_xyz.push_back(t.gt_c2w[i].topRightCorner<3, 1>());
  }
  char title[128];
  if (t.any_gt)
    std::snprintf(title, sizeof title, "%zu frames, ATE RMSE %.2f cm", t.est_c2w.size(),
                  metrics.values.at("ate_rmse_cm"));
  else
    std::snprintf(title, sizeof title, "%zu frames (no ground truth)", t.est_c2w.size());
  save_trajectory_plot((out / "trajectory.png").string(), est_xyz, gt_xyz, title);
}

fs::path live_map_file(const RunOptions& options) { return fs::path(options.out_dir) / "map_live.ply"; }

// RunOptions::live_map's snapshot after a mapping step.
void write_live_map(const SlamSystem& slam, const FrameReport& report, const RunOptions& options) {
  save_map_ply_atomically(live_map_file(options).string(), slam.map(), "frame " + std::to_string(report.index));
}

// Where process_frames stopped early, and what to say about it.
struct FramesStop {
  bool stopped = false;
  size_t frames_done = 0;
  std::string message;
};

// The frame loop: every frame from the first not yet processed (0, or the checkpoint's next),
// with a checkpoint every config.checkpoint_every frames. A stop request or an interrupt
// writes a checkpoint of the completed frames and returns where it stopped.
FramesStop process_frames(SlamSystem& slam, const Dataset& dataset, const RunOptions& options,
                          const std::optional<ClassTree>& level_tree, Totals& totals,
                          const std::function<void()>& write_checkpoint, const Say& say) {
  const size_t N = dataset.size();
  FrameLog frame_log(fs::path(options.out_dir) / "frames.jsonl", slam.frames_processed());
  const int checkpoint_every = slam.config().checkpoint_every;
  const std::string resume = ", resume with --resume " + options.out_dir;
  std::set<int> unknown_labels;  // label ids not in the tree, said once each
  for (size_t i = slam.frames_processed(); i < N; ++i) {
    if (options.should_stop && options.should_stop()) {
      write_checkpoint();
      return {true, i, "stopped at frame " + std::to_string(i) + ": checkpoint written" + resume};
    }
    const auto t0 = Clock::now();
    const Frame frame = dataset.load(i);
    if (level_tree) warn_unknown_labels(frame, *level_tree, unknown_labels, say);
    FrameReport report;
    try {
      report = slam.process(frame);
    } catch (const Interrupted&) {
      // process() undid the unfinished frame: the checkpoint holds frames 0 .. i - 1.
      write_checkpoint();
      return {true, i, "interrupted in frame " + std::to_string(i) + ": checkpoint of the " + std::to_string(i) +
                           " completed frames written" + resume};
    }
    const double frame_seconds = seconds_since(t0);
    totals.wall_seconds += frame_seconds;
    add_frame(totals, report, say);
    frame_log.append(report, dataset.timestamp(i), slam.trajectory().back(), frame_seconds, slam.map().size(),
                     slam.keyframe_count());
    if (options.live_map && report.mapped) write_live_map(slam, report, options);
    if (options.on_step) options.on_step(slam, frame, report);
    if (options.on_frame) options.on_frame(report, i + 1, N);
    if (checkpoint_every > 0 && (i + 1) % size_t(checkpoint_every) == 0 && i + 1 < N) write_checkpoint();
  }
  return {};
}

// metrics.json: the metrics and what the run was (mode, tree, backend, optimizer).
nlohmann::json metrics_json(const RunMetrics& metrics, const SlamSystem& slam, const SlamConfig& config,
                            const RunOptions& options) {
  nlohmann::json j;
  for (const auto& [k, v] : metrics.values) j[k] = v;
  j["semantic_mode"] = options.semantic_mode;
  if (slam.semantics()) {
    j["miou_levels_pct"] = metrics.miou_levels_pct;
    if (!metrics.miou_levels_greedy_pct.empty()) {
      j["decoder"] = tree_decoder_name(options.decoder);
      j["miou_levels_greedy_pct"] = metrics.miou_levels_greedy_pct;
    }
    j["tree"] = options.tree_path;
  }
  j["backend"] = options.backend;
  j["tracking_optimizer"] = config.tracking.optimizer;
  return j;
}

}  // namespace

RunMetrics run_slam(const Dataset& dataset, const SlamConfig& config, const RunOptions& options) {
  const Say say = [&](const std::string& m) {
    if (options.on_message) options.on_message(m);
  };
  const fs::path out(options.out_dir);
  const fs::path checkpoint = out / "checkpoints" / "latest.bin";
  const fs::path totals_file = out / "checkpoints" / "latest.json";
  const size_t N = dataset.size();
  if (N == 0) throw Error(dataset.path() + ": the sequence has no frames");

  // The backend by name (raster/factory.cpp); "auto" says why it fell back to the CPU.
  std::string backend_note;
  std::unique_ptr<Rasterizer> rasterizer = make_rasterizer(options.backend, &backend_note);
  if (!backend_note.empty()) say(backend_note);
  const SemanticTrees trees = semantic_trees(dataset, options);
  const std::optional<ClassTree>& level_tree = trees.levels;
  SlamSystem slam(config, dataset.intrinsics(), std::move(rasterizer), N,
                  trees.trained ? &*trees.trained : nullptr);
  if (trees.trained)
    say("semantics: " + options.semantic_mode + ", " + std::to_string(trees.trained->dims()) + " channels, " +
        std::to_string(trees.trained->classes().size()) + " classes, tree " + options.tree_path);
  // Keyframes beyond mapping.keyframe_memory_mb: scratch in the run folder, removed at the end
  // (the checkpoints hold every keyframe).
  slam.set_keyframe_spill_file((out / "keyframes.bin").string());
  Totals totals = options.resume ? resume_from(slam, checkpoint, totals_file, say) : Totals{};
  // Folders only once the inputs passed their checks: a refused run leaves nothing behind.
  fs::create_directories(out / "checkpoints");
  fs::create_directories(out / "renders");
  if (!options.resume) write_text(out / "config.json", slam_config_to_json(config) + "\n");
  write_camera_json(out / "camera.json", dataset.intrinsics());

  const auto write_checkpoint = [&] {
    slam.save_checkpoint(checkpoint.string());
    write_text(totals_file, totals_json(totals).dump(2));
    write_tum_trajectory((out / "traj_est.txt").string(), stamped(slam.trajectory(), dataset));
  };
  RunMetrics metrics;
  const auto stop = [&](size_t frames_done, const std::string& message) {
    say(message);
    metrics.stopped = true;
    metrics.frames_done = frames_done;
    return metrics;
  };

  const FramesStop frames_stop = process_frames(slam, dataset, options, level_tree, totals, write_checkpoint, say);
  if (frames_stop.stopped) return stop(frames_stop.frames_done, frames_stop.message);
  metrics.frames_done = N;
  write_checkpoint();

  // ---- evaluation; the outputs that need no images first (ground truth, map), so that a
  // frame that fails to load in the evaluation cannot take them with it ----
  say("evaluating");
  const Trajectories traj = trajectories(slam, dataset);
  if (traj.any_gt) write_tum_trajectory((out / "traj_gt.txt").string(), traj.gt_stamped);
  save_map_ply((out / "map.ply").string(), slam.map());
  if (options.live_map) fs::remove(live_map_file(options));  // map.ply is the map now
  const Evaluation evaluation = evaluate(slam, dataset, config, options, level_tree, out, say);
  if (evaluation.interrupted)  // every frame is done and checkpointed; --resume evaluates again
    return stop(N, "interrupted during evaluation: the checkpoint holds all " + std::to_string(N) +
                       " frames, --resume " + out.string() + " evaluates them");

  if (slam.map().semantic_dims() > 0) metrics.values["render_fps_semantic"] = semantic_render_fps(slam, dataset);
  fill_metrics(metrics, slam, traj, evaluation, totals, N, out);  // after every render: peak memory
  if (const SemanticTrainer* sem = slam.semantics()) write_semantic_head(*sem, out);
  write_trajectory_plot(traj, metrics, out);

  metrics.json = metrics_json(metrics, slam, config, options).dump(2);
  write_text(out / "metrics.json", metrics.json + "\n");
  return metrics;
}

}  // namespace hierslam
