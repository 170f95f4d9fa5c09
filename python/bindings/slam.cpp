// SLAM: configs, the streaming SLAM system (Slam), whole runs (run_slam), trajectory error.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <hierslam/error.h>
#include <hierslam/evaluation.h>
#include <hierslam/run.h>
#include <hierslam/semantics.h>
#include <hierslam/slam.h>
#include <hierslam/tracking.h>

#include "common.h"

namespace hierslam::pyb {

namespace {

/// The Python Slam: the C++ SlamSystem plus what the metrics need (ground truth per frame).
struct PySlam {
  std::unique_ptr<SlamSystem> system;
  std::vector<std::optional<Mat4>> ground_truth;
  std::vector<FrameReport> reports;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  double seconds = 0;

  PySlam(const SlamConfig& config, const Intrinsics& k, size_t num_frames, const ClassTree* tree,
         const std::string& backend)
      : system(std::make_unique<SlamSystem>(config, k, make_backend(backend), num_frames, tree)) {}

  FrameReport step(const Frame& frame) { return timed_frame(frame, true); }
  FrameReport track(const Frame& frame) { return timed_frame(frame, false); }

  /// A mapping step on the last tracked frame; its fields are merged into that frame's report.
  FrameReport map() {
    const auto t0 = std::chrono::steady_clock::now();
    FrameReport m;
    {
      py::gil_scoped_release release;
      m = system->map_step();
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!reports.empty() && reports.back().index == m.index) {
      FrameReport& r = reports.back();
      r.mapped = true;
      r.mapping_iterations += m.mapping_iterations;
      r.gaussians_added += m.gaussians_added;
      r.gaussians_pruned += m.gaussians_pruned;
      r.mapping_seconds += m.mapping_seconds;
      r.mapping_final_loss = m.mapping_final_loss;
      r.mapping_semantic_loss = m.mapping_semantic_loss;
    }
    return m;
  }

 private:
  FrameReport timed_frame(const Frame& frame, bool map_when_due) {
    const auto t0 = std::chrono::steady_clock::now();
    FrameReport r;
    {
      py::gil_scoped_release release;
      r = map_when_due ? system->process(frame) : system->track(frame);
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ground_truth.push_back(frame.gt_camera_to_world);
    reports.push_back(r);
    return r;
  }
};

std::string eta_text(double s) {
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(std::fmod(s, 3600) / 60));
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(std::fmod(s, 60)));
  else std::snprintf(buf, sizeof buf, "%.0fs", s);
  return buf;
}

/// One progress line on sys.stderr (overwritten in place): frame, losses, map size, ETA.
/// `per_frame`: seconds per frame so far; `gaussians` < 0: not shown.
void print_progress(const FrameReport& r, size_t done, size_t total, double per_frame, long long gaussians) {
  char buf[256], gs[48] = "";
  if (gaussians >= 0) std::snprintf(gs, sizeof gs, "%lld Gaussians  ", gaussians);
  const double eta = per_frame * double(total - done);
  std::snprintf(buf, sizeof buf, "\r[hierslam] frame %zu/%zu  track %s loss %.4g  %s%s%.2f s/frame  ETA %s   ",
                done, total, r.tracked ? (r.tracking.failed ? "FAILED" : "ok") : "-", r.tracking.final_loss,
                r.mapped ? "mapped  " : "", gs, per_frame, eta_text(eta).c_str());
  py::module_ sys = py::module_::import("sys");
  sys.attr("stderr").attr("write")(buf);
  if (done == total) sys.attr("stderr").attr("write")("\n");
  sys.attr("stderr").attr("flush")();
}

py::dict metrics_of(const PySlam& s) {
  py::dict out;
  const auto& traj = s.system->trajectory();
  out["frames"] = traj.size();
  out["num_gaussians"] = s.system->map().size();
  out["map_bytes"] = s.system->map().parameter_bytes();
  out["keyframes"] = s.system->keyframe_count();
  out["keyframe_bytes"] = s.system->keyframe_bytes();
  out["seconds_per_frame"] = traj.empty() ? 0.0 : s.seconds / traj.size();
  size_t failed = 0;
  for (const auto& r : s.reports) failed += r.tracking.failed ? 1 : 0;
  out["failed_tracks"] = failed;
  std::vector<Mat4> est, gt;
  std::vector<bool> valid;
  for (size_t i = 0; i < traj.size() && i < s.ground_truth.size(); ++i) {
    est.push_back(se3_inverse(traj[i]));
    gt.push_back(s.ground_truth[i] ? *s.ground_truth[i] : Mat4::Identity());
    valid.push_back(s.ground_truth[i].has_value());
  }
  bool any = false;
  for (bool v : valid) any = any || v;
  if (any) {
    const AteResult a = compute_ate(est, gt, valid);
    out["ate_rmse_cm"] = a.rmse * 100;
    out["ate_mean_cm"] = a.mean * 100;
    out["ate_max_cm"] = a.max * 100;
  }
  return out;
}

const char* kSlamDoc = R"doc(The SLAM system, streaming: track each frame against the map and map every
map_every-th frame (the C++ SlamSystem).

    slam = hierslam.Slam(hierslam.load_config("configs/replica.json"), dataset.intrinsics,
                         num_frames=len(dataset))
    for frame in dataset:
        report = slam.step(frame)
    slam.trajectory   # (N, 4, 4) world-to-camera estimates
    slam.metrics()    # ATE against the frames' ground truth, map size, ...

step(frame) tracks the frame and runs the mapping step when one is due (frame 0 and every t
with (t + 1) % map_every == 0), as SlamSystem::process does. The two halves can be called on
their own: track(frame) estimates the pose of the next frame and appends it to the trajectory
(and to the keyframes when one is due) without mapping; map() runs a mapping step now on the
last tracked frame, due or not:

    for frame in dataset:
        slam.track(frame)
        if slam.mapping_due(frame.index):
            slam.map()          # the same result as slam.step(frame), bit for bit

localize(frame) tracks a frame against the current map and changes nothing.

Keyframes are frame 0, every t with (t + 1) % keyframe_every == 0, and the second-to-last
frame. Only a system that knows num_frames can tell which frame is the second-to-last one:
with num_frames = 0 (streaming, length unknown) that last extra keyframe is not taken, and
keyframing ends at the last frame with (t + 1) % keyframe_every == 0.)doc";

/// A MappingConfig attribute held in one of its nested settings (`part`), named as its key.
template <class Part>
void def_mapping_number(py::class_<MappingConfig>& c, const char* name, Part MappingConfig::*part,
                        double Part::*field, const char* doc) {
  c.def_property(
      name, [part, field](const MappingConfig& m) { return (m.*part).*field; },
      [part, field](MappingConfig& m, double v) { (m.*part).*field = v; }, doc);
}

}  // namespace

void init_slam(py::module_& m) {
  py::class_<TrackingConfig>(m, "TrackingConfig", "Tracking settings (configs/*.json \"tracking\").")
      .def(py::init<>())
      .def_readwrite("optimizer", &TrackingConfig::optimizer, "\"adam\" or \"ceres\".")
      .def_readwrite("iterations", &TrackingConfig::iterations, "Adam steps, or the most Ceres iterations.")
      .def_readwrite("depth_weight", &TrackingConfig::depth_weight, "Weight of |D - D_obs|.")
      .def_readwrite("color_weight", &TrackingConfig::color_weight, "Weight of sum_c |C - C_obs|.")
      .def_readwrite("silhouette_threshold", &TrackingConfig::silhouette_threshold, "Pixels counted: silhouette above this.")
      .def_readwrite("lr_translation", &TrackingConfig::lr_translation, "Adam step on the translation, metres.")
      .def_readwrite("lr_rotation", &TrackingConfig::lr_rotation, "Adam step on the rotation, radians.")
      .def_readwrite("robust_scale", &TrackingConfig::robust_scale, "Ceres: robust loss scale.")
      .def_readwrite("pyramid_levels", &TrackingConfig::pyramid_levels, "Extra half-resolution levels tracked first.")
      .def_readwrite("pixel_stride", &TrackingConfig::pixel_stride, "Ceres and gn: residuals on the pixels of this grid only (1 = every pixel).")
      .def_readwrite("align", &TrackingConfig::align, "Align the frame to one render of the map before the optimizer.")
      .def_readwrite("align_levels", &TrackingConfig::align_levels, "align: pyramid levels of the dense alignment.")
      .def_readwrite("align_iterations", &TrackingConfig::align_iterations, "align: most Gauss-Newton iterations per level.")
      .def_readwrite("align_max_depth_diff", &TrackingConfig::align_max_depth_diff,
                     "align: correspondence gate on the depth difference at the finest level, metres.")
      .def_readwrite("min_visible_fraction", &TrackingConfig::min_visible_fraction, "Failure: fewer masked pixels than this fraction.")
      .def_readwrite("loss_jump", &TrackingConfig::loss_jump, "Failure: loss per pixel above this times the previous frame's.");

  py::class_<MappingConfig> mapping(m, "MappingConfig", "Mapping settings (configs/*.json \"mapping\").");
  mapping
      .def(py::init<>())
      .def_readwrite("iterations", &MappingConfig::iterations, "Iterations per mapping step.")
      .def_readwrite("first_frame_iterations", &MappingConfig::first_frame_iterations, "Iterations of the first mapping step.")
      .def_readwrite("map_every", &MappingConfig::map_every, "A mapping step at frame 0 and every t with (t + 1) % map_every == 0.")
      .def_readwrite("keyframe_every", &MappingConfig::keyframe_every, "Keyframe spacing.")
      .def_readwrite("keyframe_memory_mb", &MappingConfig::keyframe_memory_mb,
                     "MiB of keyframe pixels kept in memory; older keyframes spill to a file (0: no budget).")
      .def_readwrite("window", &MappingConfig::window, "Keyframes optimised together.")
      .def_readwrite("semantic_pixels", &MappingConfig::semantic_pixels,
                     "The semantic loss on about this many random pixels of a view per iteration (0: every pixel).")
      .def_readwrite("semantic_every", &MappingConfig::semantic_every,
                     "The semantic loss on every n-th mapping iteration of a step (1: every one).")
      .def_readwrite("semantic_init", &MappingConfig::semantic_init,
                     "Where a new Gaussian's embedding starts: 'random' (the reference's) or 'labels' "
                     "(the code of its pixel's class, and F at the decoder of the codes).")
      .def_readwrite("overlap_pixels", &MappingConfig::overlap_pixels, "Pixels sampled for the overlap test.")
      .def_readwrite("overlap_border", &MappingConfig::overlap_border, "Border kept clear in the overlap test, px.")
      .def_readwrite("densify_silhouette", &MappingConfig::densify_silhouette, "Densify where the silhouette is below this.")
      .def_readwrite("densify_depth_factor", &MappingConfig::densify_depth_factor, "Densify where the render lies behind by more than this x the median depth error.")
      .def_readwrite("prune_opacity", &MappingConfig::prune_opacity, "Prune opacity below this.")
      .def_readwrite("prune_radius_factor", &MappingConfig::prune_radius_factor, "Prune radius above this x the scene radius.")
      .def_readwrite("prune_iterations", &MappingConfig::prune_iterations, "Mapping iterations at which to prune.");
  // The loss weights and learning rates are nested structs in C++ (MappingConfig::loss,
  // ::learning_rates); Python names them as the config file's keys.
  def_mapping_number(mapping, "lr_means", &MappingConfig::learning_rates, &MappingLearningRates::means,
                     "Adam learning rate of the means.");
  def_mapping_number(mapping, "lr_colors", &MappingConfig::learning_rates, &MappingLearningRates::colors,
                     "Adam learning rate of the colours.");
  def_mapping_number(mapping, "lr_opacity", &MappingConfig::learning_rates, &MappingLearningRates::opacity,
                     "Adam learning rate of the opacity logits.");
  def_mapping_number(mapping, "lr_log_radii", &MappingConfig::learning_rates, &MappingLearningRates::log_radii,
                     "Adam learning rate of the log radii.");
  def_mapping_number(mapping, "lr_semantics", &MappingConfig::learning_rates, &MappingLearningRates::semantics,
                     "Adam learning rate of the semantic embeddings.");
  def_mapping_number(mapping, "depth_weight", &MappingConfig::loss, &MappingLossWeights::depth,
                     "Loss weight of the mean depth L1.");
  def_mapping_number(mapping, "color_weight", &MappingConfig::loss, &MappingLossWeights::color,
                     "Loss weight of the colour term.");
  def_mapping_number(mapping, "ssim_weight", &MappingConfig::loss, &MappingLossWeights::ssim,
                     "Share of (1 - SSIM) in the colour term.");
  def_mapping_number(mapping, "semantic_weight", &MappingConfig::loss, &MappingLossWeights::semantic,
                     "Loss weight of the semantic term.");

  py::class_<SlamConfig>(m, "SlamConfig",
      "A SLAM config: tracking, mapping and run settings (load_config reads one; SlamConfig() "
      "has the defaults). Fields are writable; to_json() gives the text a run writes.")
      .def(py::init<>())
      .def_readwrite("tracking", &SlamConfig::tracking, "TrackingConfig (a reference into this config).")
      .def_readwrite("mapping", &SlamConfig::mapping, "MappingConfig (a reference into this config).")
      .def_readwrite("downscale", &SlamConfig::downscale, "Frame resize factor: open the dataset with it (open_dataset(..., downscale=...)), as hierslam_run does.")
      .def_readwrite("crop_edge", &SlamConfig::crop_edge, "Pixels cropped off every border: open the dataset with it, as hierslam_run does.")
      .def_readwrite("eval_every", &SlamConfig::eval_every, "Evaluate frame 0 and every t with (t + 1) % eval_every == 0.")
      .def_readwrite("checkpoint_every", &SlamConfig::checkpoint_every, "Checkpoint spacing in frames (0: never).")
      .def_readwrite("seed", &SlamConfig::seed, "Seed of every random choice.")
      .def_readwrite("source", &SlamConfig::source, "The file it was read from (\"\" when built in code).")
      .def("to_json", &slam_config_to_json, "The config as JSON text (every key).")
      .def("__repr__", [](const SlamConfig& c) { return "SlamConfig(source='" + c.source + "')"; });

  m.def("load_slam_config", &load_slam_config, py::arg("path"),
        "Read a config JSON (see configs/); unknown keys and bad values raise hierslam.Error "
        "naming the file and the key. (hierslam.load_config also takes a dict.)");
  m.def("parse_slam_config", &parse_slam_config, py::arg("text"), py::arg("name") = "config",
        "The same from JSON text; `name` stands for the file in messages, `source` stays \"\".");

  py::class_<TrackingResult>(m, "TrackingResult", "The outcome of tracking one frame.")
      .def_property_readonly("world_to_camera", [](const TrackingResult& r) { return pose_to_numpy(r.world_to_camera); },
                             "(4, 4) the estimate.")
      .def_readonly("initial_loss", &TrackingResult::initial_loss, "Loss at the initial pose.")
      .def_readonly("final_loss", &TrackingResult::final_loss, "Loss at the returned pose.")
      .def_readonly("masked_pixels", &TrackingResult::masked_pixels, "Pixels in the loss at the returned pose.")
      .def_readonly("valid_pixels", &TrackingResult::valid_pixels, "Pixels with valid observed depth.")
      .def_readonly("iterations", &TrackingResult::iterations, "Optimizer iterations run.")
      .def_readonly("renders", &TrackingResult::renders, "Forward passes.")
      .def_readonly("seconds", &TrackingResult::seconds, "Wall time, seconds.")
      .def_readonly("failed", &TrackingResult::failed, "Too few visible pixels or a loss jump.")
      .def_readonly("failure", &TrackingResult::failure, "Why, when failed.");

  py::class_<FrameReport>(m, "FrameReport", "What one Slam.step did.")
      .def_readonly("index", &FrameReport::index, "The frame index.")
      .def_readonly("tracking", &FrameReport::tracking, "TrackingResult (frame 0 is anchored at its ground truth, not tracked).")
      .def_readonly("tracked", &FrameReport::tracked, "Whether the frame was tracked (frame 0 is not).")
      .def_readonly("mapped", &FrameReport::mapped, "A mapping step ran after this frame.")
      .def_readonly("keyframe", &FrameReport::keyframe, "Whether the frame became a keyframe.")
      .def_readonly("gaussians_added", &FrameReport::gaussians_added, "Gaussians added by densification.")
      .def_readonly("gaussians_pruned", &FrameReport::gaussians_pruned, "Gaussians pruned.")
      .def_readonly("mapping_iterations", &FrameReport::mapping_iterations, "Mapping iterations run after this frame.")
      .def_readonly("mapping_seconds", &FrameReport::mapping_seconds, "Wall time of the mapping step, seconds.")
      .def_readonly("gaussians_in_view", &FrameReport::gaussians_in_view,
                    "Gaussians the mapping step optimised: those some view of its window may see.")
      .def_readonly("gaussians_in_map", &FrameReport::gaussians_in_map, "Gaussians in the map at the mapping step.")
      .def_readonly("mapping_final_loss", &FrameReport::mapping_final_loss, "Final mapping loss.")
      .def_readonly("mapping_semantic_loss", &FrameReport::mapping_semantic_loss, "semantic_weight x L_sem of the last mapping iteration.")
      .def_readonly("loss_jump", &FrameReport::loss_jump, "The tracking loss per pixel jumped (TrackingConfig.loss_jump).")
      .def("__repr__", [](const FrameReport& r) {
        return "FrameReport(index=" + std::to_string(r.index) + (r.tracked ? ", tracked" : "") +
               (r.mapped ? ", mapped" : "") + (r.keyframe ? ", keyframe" : "") +
               (r.tracking.failed ? ", FAILED" : "") + ")";
      });

  py::class_<PySlam>(m, "Slam", kSlamDoc)
      .def(py::init([](const SlamConfig& c, const Intrinsics& k, size_t n, const ClassTree* tree, const std::string& b) {
             return std::make_unique<PySlam>(c, k, n, tree && tree->dims() > 0 ? tree : nullptr, b);
           }),
           py::arg("config"), py::arg("intrinsics"), py::arg("num_frames") = 0, py::kw_only(),
           py::arg("tree") = py::none(), py::arg("backend") = "cpu",
           "A SLAM system for frames of `intrinsics`; num_frames (0 = unknown) lets the "
           "second-to-last frame be a keyframe. tree: a Tree turns semantics on (hierarchical; "
           "Tree.flat(classes) for the flat mode): the map carries tree.dims channels and frames "
           "need label images.")
      .def("step", &PySlam::step, py::arg("frame"),
           "Track `frame` (its index must be the next one: frames_processed) and map when due. "
           "Returns a FrameReport.")
      .def("track", &PySlam::track, py::arg("frame"),
           "Track `frame` (its index must be the next one: frames_processed) without mapping: "
           "its pose estimate joins the trajectory, and it becomes a keyframe when one is due. "
           "Frame 0 is anchored at its ground truth and seeds the map. Returns a FrameReport.")
      .def("map", &PySlam::map,
           "Run a mapping step now on the last tracked frame (densify, then optimise the map over "
           "the window of overlapping keyframes), whether due or not. Returns a FrameReport with "
           "the mapping fields; they are also added to that frame's entry in `reports`. Raises "
           "RuntimeError when no frame was tracked since construction or load_checkpoint.")
      .def("mapping_due", [](const PySlam& s, int t) { return s.system->mapping_due(t); }, py::arg("index"),
           "Whether step() maps after frame `index` (frame 0 and (index + 1) % map_every == 0).")
      .def("localize",
           [](PySlam& s, const Frame& frame, const py::handle& initial) {
             const auto& traj = s.system->trajectory();
             Mat4 init = Mat4::Identity();
             if (!initial.is_none()) init = pose_from(initial, "Slam.localize: initial_world_to_camera");
             else if (traj.size() >= 2) init = predict_constant_velocity(traj[traj.size() - 2], traj.back());
             else if (traj.size() == 1) init = traj.back();
             else if (frame.gt_camera_to_world) init = se3_inverse(*frame.gt_camera_to_world);
             const TrackingConfig& cfg = s.system->config().tracking;
             auto optimizer = make_pose_optimizer(cfg.optimizer);
             py::gil_scoped_release release;
             return optimizer->track(s.system->map(), frame, init, s.system->rasterizer(), cfg);
           },
           py::arg("frame"), py::arg("initial_world_to_camera") = py::none(),
           "Track `frame` against the current map with the config's optimizer, from "
           "initial_world_to_camera (default: the constant-velocity prediction from the last two "
           "estimates, as step does). Changes nothing: neither the map, nor the trajectory.")
      .def("run",
           [](PySlam& s, const Dataset& d, bool progress) {
             std::vector<FrameReport> out;
             const size_t total = d.size();
             const auto t0 = std::chrono::steady_clock::now();
             for (size_t i = s.system->frames_processed(); i < total; ++i) {
               Frame f;
               {
                 py::gil_scoped_release release;
                 f = d.load(i);
               }
               out.push_back(s.step(f));
               if (progress) {
                 const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                 print_progress(out.back(), i + 1, total, el / out.size(), (long long)s.system->map().size());
               }
               if (PyErr_CheckSignals() != 0) throw py::error_already_set();
             }
             return out;
           },
           py::arg("dataset"), py::arg("progress") = true,
           "Step through the remaining frames of `dataset` (from frames_processed on), printing a "
           "progress line on stderr when `progress`. Returns the FrameReports. Ctrl-C stops "
           "between frames (KeyboardInterrupt); the system keeps the frames done.")
      .def_property_readonly("trajectory", [](const PySlam& s) { return poses_to_numpy(s.system->trajectory()); },
                             "(N, 4, 4) float64 world-to-camera estimates of the frames processed (a copy).")
      .def_property_readonly("gaussian_map", [](const PySlam& s) { return PyGaussianMap(GaussianMap(s.system->map())); },
                             "A copy of the current map (a GaussianMap snapshot; later steps do not change it).")
      .def_property_readonly("reports", [](const PySlam& s) { return s.reports; }, "FrameReports of the frames stepped.")
      .def_property_readonly("config", [](const PySlam& s) { return s.system->config(); }, "The config (a copy).")
      .def_property_readonly("frames_processed", [](const PySlam& s) { return s.system->frames_processed(); }, "Frames stepped so far (the next frame index).")
      .def_property_readonly("keyframe_count", [](const PySlam& s) { return s.system->keyframe_count(); }, "Keyframes held.")
      .def_property_readonly("keyframe_bytes", [](const PySlam& s) { return s.system->keyframe_bytes(); }, "Bytes held for keyframes in memory.")
      .def_property_readonly("keyframe_spilled_bytes", [](const PySlam& s) { return s.system->keyframe_spilled_bytes(); },
                             "Keyframe bytes spilled to the keyframe file (beyond mapping.keyframe_memory_mb).")
      .def("metrics", &metrics_of,
           "A dict: frames, num_gaussians, map_bytes, keyframes, keyframe_bytes, seconds_per_frame, "
           "failed_tracks, and with ground truth ate_rmse_cm, ate_mean_cm, ate_max_cm (estimate "
           "aligned rigidly to the ground truth). run_slam computes the full metrics.json.")
      .def("save_checkpoint",
           [](const PySlam& s, const std::string& path) {
             py::gil_scoped_release release;
             s.system->save_checkpoint(path);
           },
           py::arg("path"), "Write everything needed to continue bit for bit.")
      .def("load_checkpoint",
           [](PySlam& s, const std::string& path) {
             py::gil_scoped_release release;
             s.system->load_checkpoint(path);
           },
           py::arg("path"),
           "Restore a checkpoint written with the same config and intrinsics (metrics() then only "
           "counts frames stepped since).");

  py::class_<RunMetrics>(m, "RunMetrics", "The result of run_slam.")
      .def_readonly("values", &RunMetrics::values, "metrics.json's numbers by key (the README's outputs table).")
      .def_readonly("miou_levels_pct", &RunMetrics::miou_levels_pct, "With semantics: mIoU per level, root side first.")
      .def_readonly("miou_levels_greedy_pct", &RunMetrics::miou_levels_greedy_pct,
                    "Hier mode: mIoU per level with the greedy decoder (beside miou_levels_pct's decoder).")
      .def_readonly("json", &RunMetrics::json, "metrics.json's text.")
      .def_readonly("stopped", &RunMetrics::stopped, "The run stopped early (no metrics computed).")
      .def_readonly("frames_done", &RunMetrics::frames_done, "Frames processed.")
      .def("__getitem__", [](const RunMetrics& r, const std::string& k) {
        auto it = r.values.find(k);
        if (it == r.values.end()) throw py::key_error(k);
        return it->second;
      });

  m.def("run_slam",
        [](const Dataset& d, const SlamConfig& config, const std::string& out_dir, bool resume,
           const std::string& backend, const std::string& semantic_mode, const std::string& tree,
           const std::string& decoder, bool progress, const py::object& on_frame, const py::object& on_step) {
          make_backend(backend);  // ValueError now rather than a C++ error later
          RunOptions o;
          o.out_dir = out_dir, o.resume = resume, o.backend = backend;
          o.semantic_mode = semantic_mode, o.tree_path = tree;
          try {
            o.decoder = tree_decoder(decoder);
          } catch (const Error& e) {
            throw py::value_error(std::string("run_slam: ") + e.what());
          }
          bool interrupted = false;
          const auto t0 = std::chrono::steady_clock::now();
          o.on_frame = [&](const FrameReport& r, size_t done, size_t total) {
            py::gil_scoped_acquire gil;
            if (progress) {
              const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              print_progress(r, done, total, el / std::max<size_t>(done, 1), -1);
            }
            if (!on_frame.is_none()) on_frame(r, done, total);
          };
          if (!on_step.is_none())
            o.on_step = [&](const SlamSystem& slam, const Frame& frame, const FrameReport& r) {
              py::gil_scoped_acquire gil;
              // The map and F are copied only when a mapping step changed them (tracking leaves
              // them as they were).
              py::object map = r.mapped ? py::cast(PyGaussianMap(GaussianMap(slam.map()))) : py::none();
              py::object head = r.mapped && slam.semantics() ? py::cast(LinearHead(slam.semantics()->head()))
                                                             : py::none();
              on_step(frame, r, pose_to_numpy(slam.trajectory().back()), map, head);
            };
          o.on_message = [&](const std::string& msg) {
            if (!progress) return;
            py::gil_scoped_acquire gil;
            py::module_::import("sys").attr("stderr").attr("write")("\n[hierslam] " + msg + "\n");
          };
          o.should_stop = [&] {
            py::gil_scoped_acquire gil;
            if (PyErr_CheckSignals() != 0) {
              PyErr_Clear();
              interrupted = true;
            }
            return interrupted;
          };
          RunMetrics r;
          {
            py::gil_scoped_release release;
            r = run_slam(d, config, o);
          }
          if (interrupted) {
            PyErr_SetNone(PyExc_KeyboardInterrupt);
            throw py::error_already_set();
          }
          return r;
        },
        py::arg("dataset"), py::arg("config"), py::arg("out_dir"), py::kw_only(), py::arg("resume") = false,
        py::arg("backend") = "cpu", py::arg("semantic_mode") = "none", py::arg("tree") = "",
        py::arg("decoder") = "path_head", py::arg("progress") = true, py::arg("on_frame") = py::none(),
        py::arg("on_step") = py::none(),
        "Run SLAM over every frame of `dataset` as hierslam_run does, writing its outputs "
        "(traj_est.txt, metrics.json, map.ply, renders/, checkpoints/ ...) into out_dir. "
        "semantic_mode \"none\", \"flat\" or \"hier\" with `tree` a tree file (docs/formats.md, \"Class-tree file\"; "
        "the dataset must have labels); decoder \"path_head\" (default), \"path\" or \"greedy\" decodes hier mode's levels "
        "(miou_levels_pct; the greedy figures are in miou_levels_greedy_pct either way). on_frame(report, done, total) is called after every frame; on_step(frame, report, world_to_camera, gaussian_map, head) before it, "
        "with the frame as tracked, its estimate ((4, 4)) and, after a mapping step, a copy of the map and, with semantics, "
        "of F (a LinearHead; else None): for viewers. Ctrl-C stops after a "
        "checkpoint (resume=True continues) and raises KeyboardInterrupt. Returns RunMetrics.");

  py::class_<AteResult>(m, "AteResult", "Absolute trajectory error of camera centres (metres).")
      .def_readonly("frames", &AteResult::frames, "Frames compared (those with valid ground truth).")
      .def_readonly("rmse", &AteResult::rmse, "sqrt(mean e_i^2), metres.")
      .def_readonly("mean", &AteResult::mean, "Mean e_i, metres.")
      .def_readonly("max", &AteResult::max, "Max e_i, metres.")
      .def_readonly("alignment", &AteResult::alignment, "(4, 4) estimate -> ground truth.")
      .def_readonly("errors", &AteResult::errors, "Per-frame error, NaN for skipped frames.");
  m.def("compute_ate",
        [](const py::handle& estimate, const py::handle& ground_truth) {
          auto poses = [](const py::handle& h, const std::string& name) {
            py::array a = as_array(h, name);
            check_float_dtype(a, name);
            if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4)
              throw py::value_error(name + ": expected shape (N, 4, 4), got " + shape_str(a));
            auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
            auto u = d.unchecked<3>();
            std::vector<Mat4> out(a.shape(0));
            for (py::ssize_t i = 0; i < a.shape(0); ++i)
              for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) out[i](r, c) = u(i, r, c);
            return out;
          };
          auto e = poses(estimate, "compute_ate: estimate");
          auto g = poses(ground_truth, "compute_ate: ground_truth");
          if (e.size() != g.size()) throw py::value_error("compute_ate: ground_truth: length differs from estimate's");
          return compute_ate(e, g);
        },
        py::arg("estimate"), py::arg("ground_truth"),
        "ATE of camera-to-world (N, 4, 4) estimates against ground truth (frames with NaN ground "
        "truth skipped), after rigid alignment.");
  m.def("predict_constant_velocity", &predict_constant_velocity, py::arg("previous"), py::arg("last"),
        "Constant-velocity prediction of the next world-to-camera pose: (T_last T_prev^-1) T_last.");
}

}  // namespace hierslam::pyb
