#pragma once
// A whole SLAM run over a dataset, with its outputs (the README's outputs table):
// traj_est.txt / traj_gt.txt, metrics.json, map.ply, renders/, trajectory.png, config.json,
// frames.jsonl (a line per frame as it completes), camera.json, map_live.ply while it runs
// with RunOptions::live_map, and checkpoints/ every config.checkpoint_every frames, from which resume continues. While it
// runs, keyframes beyond mapping.keyframe_memory_mb are spilled to keyframes.bin (removed when
// run_slam returns).
#include <functional>
#include <map>
#include <string>

#include <hierslam/dataset.h>
#include <hierslam/slam.h>

namespace hierslam {

struct RunOptions {
  std::string out_dir;          ///< created if missing
  bool resume = false;          ///< continue from out_dir/checkpoints/latest.bin
  std::string backend = "cpu";  ///< rasterizer backend
  /// "none", "flat" (the tree's leaves as classes, one level) or "hier" (the tree).
  std::string semantic_mode = "none";
  /// The class tree (docs/formats.md, "Class-tree file") for flat and hier; its classes must be the
  /// dataset's ids (the dataset must have label images).
  std::string tree_path;
  /// How hier mode decodes each level from the rendered embedding for the per-level renders and
  /// miou_levels_pct (semantics.h, TreeDecoder): the best path with F's scores at the leaves
  /// (default), the best path of the embedding alone, or greedy top down. The greedy figures are
  /// reported beside them either way (miou_levels_greedy_pct).
  TreeDecoder decoder = TreeDecoder::PathWithHead;
  /// After every mapping step, the map so far as out_dir/map_live.ply (save_map_ply_atomically,
  /// its header's comment "frame N" naming the frame mapped), for viewers that follow the run
  /// folder (hierslam-view --live). Removed once a finished run has written map.ply; a stopped
  /// run leaves it.
  bool live_map = false;
  /// Called after every frame with its report, the frames done and the total.
  std::function<void(const FrameReport&, size_t done, size_t total)> on_frame;
  /// Called after every frame, before on_frame, with the system as it is then (its map,
  /// trajectory, keyframes), the frame and its report: for viewers that show the map as it
  /// grows. It must not keep references past the call.
  std::function<void(const SlamSystem&, const Frame&, const FrameReport&)> on_step;
  /// Called for messages worth a line of the log (failed tracks, checkpoints, evaluation).
  std::function<void(const std::string&)> on_message;
  /// Polled between frames; returning true stops the run after writing a checkpoint and the
  /// trajectory so far (run_slam then returns with RunMetrics::stopped set).
  std::function<bool()> should_stop;
};

/// The metrics of a finished run, as written to metrics.json (numbers by key; the keys of
/// the README's outputs table). Values that do not apply are absent.
struct RunMetrics {
  std::map<std::string, double> values;
  std::vector<double> miou_levels_pct;  ///< with semantics: per level, root side first
  /// Hier mode: the same with the greedy decoder (equal to miou_levels_pct when it decodes).
  std::vector<double> miou_levels_greedy_pct;
  std::string json;  ///< metrics.json's text
  bool stopped = false;  ///< should_stop ended the run early: no metrics were computed
  size_t frames_done = 0;
};

/// Runs SLAM over every frame of `dataset` and writes the outputs into options.out_dir.
/// When stopped (an exception, a signal), what was written stays: the last checkpoint and the
/// trajectory so far (traj_est.txt is rewritten at every checkpoint).
RunMetrics run_slam(const Dataset& dataset, const SlamConfig& config, const RunOptions& options);

}  // namespace hierslam
