#pragma once
// The SLAM loop: track each frame against the map, and every map_every-th frame densify and
// optimise the map over a window of overlapping keyframes (docs/method.md).
//
//   SlamConfig config = load_slam_config("configs/replica.json");
//   SlamSystem slam(config, dataset->intrinsics(), make_cpu_rasterizer(), dataset->size());
//   for (size_t i = 0; i < dataset->size(); ++i) slam.process(dataset->load(i));
//   slam.trajectory();  // world-to-camera estimates
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <hierslam/camera.h>
#include <hierslam/dataset.h>
#include <hierslam/gaussian_map.h>
#include <hierslam/mapping_settings.h>
#include <hierslam/rasterizer.h>
#include <hierslam/semantics.h>
#include <hierslam/tracking.h>

namespace hierslam {

struct MappingConfig {
  int iterations = 60;       ///< per mapping step
  /// Iterations of the first mapping step (frame 0's map anchors every later track; with only
  /// 60, the tracking minimum of frame 1 sits millimetres off on generated data).
  int first_frame_iterations = 200;
  int map_every = 8;         ///< a mapping step at frame 0 and every t with (t + 1) % map_every == 0
  int keyframe_every = 5;    ///< keyframes: frame 0, (t + 1) % keyframe_every == 0, second-to-last
  int window = 24;           ///< keyframes optimised together, current frame included
  int overlap_pixels = 1600; ///< pixels sampled to test a keyframe's overlap with the frame
  int overlap_border = 20;   ///< px kept clear of the keyframe's border in that test
  /// Keyframe pixels (colour, depth, labels) kept in memory at most, MiB; beyond it the oldest
  /// keyframes' pixels go to a spill file and are read back when a mapping window picks them
  /// (poses stay in memory). 0: no budget, every keyframe stays in memory. Fractions allowed.
  double keyframe_memory_mb = 512;
  /// Step sizes of the Adam groups (config keys lr_means, lr_colors, lr_opacity, lr_log_radii,
  /// lr_semantics).
  MappingLearningRates learning_rates;
  /// Weights of the loss (config keys depth_weight, color_weight, ssim_weight, semantic_weight).
  MappingLossWeights loss;
  /// The semantic loss on about this many pixels of a view per iteration, a fresh random set
  /// each iteration (the rest of the view gets no semantic loss and no semantic gradient);
  /// 0: every pixel. Colour and depth always use every pixel.
  int semantic_pixels = 0;
  /// The semantic loss on every n-th iteration of a mapping step (iterations 0, n, 2n, ...);
  /// the others render and optimise colour and depth alone (no semantic channels, no step of
  /// the embeddings or of F), at the cost of a mapping iteration without semantics. 1: every one.
  int semantic_every = 1;
  /// Where a new Gaussian's semantic embedding starts: "random" (uniform in [0, 1), the
  /// reference's) or "labels" (the code of its pixel's class in the frame's label image, as its
  /// colour starts at the pixel's; random where the class is unknown). Used with semantics only.
  std::string semantic_init = "random";
  // Densification before each mapping step: a Gaussian per pixel with valid depth where the
  // silhouette is below densify_silhouette, or where the render lies behind the observation
  // by more than densify_depth_factor x the median depth error.
  double densify_silhouette = 0.5;
  double densify_depth_factor = 50.0;
  // Pruning at the listed mapping iterations: opacity below prune_opacity, or radius above
  // prune_radius_factor x the scene radius (max depth of frame 0 / 3).
  double prune_opacity = 0.005;
  double prune_radius_factor = 0.1;
  std::vector<int> prune_iterations = {0, 20};
};

struct SlamConfig {
  TrackingConfig tracking;
  MappingConfig mapping;
  /// Resize every frame by this factor (0.5 halves each side); 1 keeps the data's size.
  double downscale = 1.0;
  int crop_edge = 0;
  /// Evaluate frame 0 and every t with (t + 1) % eval_every == 0.
  int eval_every = 5;
  /// Write a checkpoint every this many frames (0: never).
  int checkpoint_every = 100;
  /// Seed of every random choice (window sampling, new embeddings): same seed, same run.
  uint64_t seed = 0;
  /// The file it was read from, for messages ("" when built in code).
  std::string source;
};

/// Reads a config JSON (see configs/). Keys not given keep the defaults above; an unknown
/// key, a value of the wrong type or out of range is an error naming the file and the key.
SlamConfig load_slam_config(const std::string& path);
/// The same from JSON text held in memory; `name` stands for the file in messages, and the
/// config's `source` stays "" (it was not read from a file).
SlamConfig parse_slam_config(const std::string& text, const std::string& name = "config");
/// The config as JSON text (every key), as written into a run's output folder.
std::string slam_config_to_json(const SlamConfig& config);

/// What one frame did.
struct FrameReport {
  int index = 0;
  TrackingResult tracking;     ///< frame 0 is not tracked: anchored at its ground truth
  bool tracked = false;
  bool mapped = false;         ///< a mapping step ran after this frame
  bool keyframe = false;
  size_t gaussians_added = 0;  ///< by densification
  size_t gaussians_pruned = 0;
  int mapping_iterations = 0;
  double mapping_seconds = 0;
  /// Gaussians the mapping step optimised: those some view of its window may see (the others
  /// would not change), out of the map's gaussians_in_map then.
  size_t gaussians_in_view = 0, gaussians_in_map = 0;
  double mapping_final_loss = 0;
  double mapping_semantic_loss = 0;  ///< semantic_weight x L_sem of the last mapping iteration
  bool loss_jump = false;      ///< tracking loss per pixel jumped (see TrackingConfig::loss_jump)
};

class SlamSystem {
 public:
  /// `num_frames` (0 = unknown, as in streaming) lets the second-to-last frame be a keyframe.
  /// `semantic_tree` (null: no semantics) turns semantics on, the one way to: the map carries
  /// tree.dims() channels, every mapping iteration adds mapping.semantic_weight x L_sem on the
  /// views' label images, and F (the linear head) is trained with it. Pass
  /// ClassTree::flat(classes) for the flat mode. The tree is copied.
  SlamSystem(const SlamConfig& config, const Intrinsics& intrinsics,
             std::unique_ptr<Rasterizer> rasterizer, size_t num_frames = 0,
             const ClassTree* semantic_tree = nullptr);
  ~SlamSystem();
  SlamSystem(const SlamSystem&) = delete;
  SlamSystem& operator=(const SlamSystem&) = delete;
  /// The semantic trainer (tree and F), or null without semantics.
  const SemanticTrainer* semantics() const;

  /// Tracks frame `frame.index` (which must be the next one), then maps when it is due:
  /// track(frame), then map_step() at frame 0 and every t with (t + 1) % map_every == 0.
  /// When an interrupt is requested (interrupt.h) it stops within the current iteration,
  /// restores the state of the last completed frame and throws Interrupted.
  FrameReport process(const Frame& frame);

  /// The tracking half of process(): estimates the pose of frame `frame.index` (which must be
  /// the next one; frame 0 is anchored at its ground truth and seeds the map), appends it to the
  /// trajectory and keeps the frame as a keyframe when one is due. The frame is kept (a copy)
  /// as the one map_step() optimises. Runs no mapping step, whether due or not.
  FrameReport track(const Frame& frame);
  /// The mapping half of process(), run now on the last tracked frame at its estimated pose:
  /// densification (not at frame 0) and the optimisation over the window of overlapping
  /// keyframes, with first_frame_iterations at frame 0. May be called whenever the caller
  /// chooses (also twice; each call densifies and optimises again). The report holds the
  /// mapping fields. Throws when no frame has been tracked since construction or
  /// load_checkpoint (a checkpoint does not hold the last frame's images).
  FrameReport map_step();
  /// Whether a mapping step is due after frame `t` (frame 0 and (t + 1) % map_every == 0).
  bool mapping_due(int t) const;

  const GaussianMap& map() const;
  /// World-to-camera estimates of the frames processed so far.
  const std::vector<Mat4>& trajectory() const;
  const SlamConfig& config() const;
  Rasterizer& rasterizer();
  size_t frames_processed() const;
  size_t keyframe_count() const;
  /// Keyframe pixel bytes held in memory (8-bit colour, float depth, int32 labels with
  /// semantics): at most mapping.keyframe_memory_mb MiB.
  size_t keyframe_bytes() const;
  /// Keyframe pixel bytes spilled to the spill file (0 while within the budget).
  size_t keyframe_spilled_bytes() const;
  /// Where keyframes beyond mapping.keyframe_memory_mb are spilled (run_slam: the run folder's
  /// keyframes.bin). Without one, an anonymous temporary file in the system's temporary folder
  /// (TMPDIR). The file is created on the first spill and removed with the system; call this
  /// before the first keyframe is spilled (throws after).
  void set_keyframe_spill_file(const std::string& path);

  /// Everything needed to continue bit for bit: map, keyframes, poses, counters.
  void save_checkpoint(const std::string& path) const;
  /// Restores a checkpoint written by save_checkpoint with the same config and intrinsics.
  void load_checkpoint(const std::string& path);

 private:
  /// map_step's work: fills the mapping fields of `report` (process passes the frame's).
  void map_into(FrameReport& report);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hierslam
