// The SLAM loop (slam.h): frame 0 seeds the map at its ground-truth pose; every later frame is
// tracked from a constant-velocity guess (track); a mapping step (densify, then optimise over a
// window of overlapping keyframes: map_step) runs at frame 0 and every t with (t + 1) % map_every
// == 0. process() is the two in that order.
#include <hierslam/error.h>
#include <hierslam/interrupt.h>
#include <hierslam/map_init.h>
#include <hierslam/slam.h>

#include <algorithm>
#include <optional>
#include <string>

#include "slam/mapping/keyframes.h"
#include "slam/mapping/mapper.h"
#include "slam/random.h"
#include "slam/system_state.h"

namespace hierslam {

using slam::Keyframe;
using slam::Random;

SlamSystem::SlamSystem(const SlamConfig& config, const Intrinsics& intrinsics,
                       std::unique_ptr<Rasterizer> rasterizer, size_t num_frames,
                       const ClassTree* semantic_tree)
    : impl_(std::make_unique<Impl>()) {
  if (!rasterizer) throw Error("SlamSystem: no rasterizer");
  if (!intrinsics.valid()) throw Error("SlamSystem: invalid intrinsics");
  impl_->config = config;
  impl_->intrinsics = intrinsics;
  impl_->rasterizer = std::move(rasterizer);
  impl_->optimizer = make_pose_optimizer(config.tracking.optimizer);
  if (config.mapping.semantic_init != "random" && config.mapping.semantic_init != "labels")
    throw Error("SlamSystem: mapping.semantic_init '" + config.mapping.semantic_init + "' (choose random or labels)");
  impl_->num_frames = num_frames;
  impl_->keyframes.set_budget_bytes(slam::keyframe_budget_bytes(config.mapping));
  if (semantic_tree) {
    if (semantic_tree->dims() <= 0) throw Error("SlamSystem: the semantic tree has no semantic channels");
    SemanticTrainer::Settings settings;
    settings.mapping_iterations = std::max(1, config.mapping.iterations);
    settings.seed = uint32_t(config.seed);
    // With embeddings seeded at their classes' codes, F starts as those codes' decoder (a
    // class's logit 3 per level where its code agrees with h's). The scale was measured: 20
    // frames at 600x340 with 25,000 semantic pixels, mIoU through F 95.3 % with PyTorch's
    // initialisation, 98.4 % at scale 1, 98.8 % at 3.
    if (config.mapping.semantic_init == "labels") settings.head_from_codes = 3.0;
    impl_->semantics = std::make_unique<SemanticTrainer>(*semantic_tree, settings);
    impl_->map = GaussianMap(semantic_tree->dims());
  }
}

SlamSystem::~SlamSystem() = default;

const SemanticTrainer* SlamSystem::semantics() const { return impl_->semantics.get(); }

const GaussianMap& SlamSystem::map() const { return impl_->map; }
const std::vector<Mat4>& SlamSystem::trajectory() const { return impl_->trajectory; }
const SlamConfig& SlamSystem::config() const { return impl_->config; }
Rasterizer& SlamSystem::rasterizer() { return *impl_->rasterizer; }
size_t SlamSystem::frames_processed() const { return impl_->trajectory.size(); }
size_t SlamSystem::keyframe_count() const { return impl_->keyframes.size(); }
size_t SlamSystem::keyframe_bytes() const { return impl_->keyframes.memory_bytes(); }
size_t SlamSystem::keyframe_spilled_bytes() const { return impl_->keyframes.spilled_bytes(); }
void SlamSystem::set_keyframe_spill_file(const std::string& path) { impl_->keyframes.set_spill_path(path); }

bool SlamSystem::mapping_due(int t) const { return t == 0 || (t + 1) % impl_->config.mapping.map_every == 0; }

FrameReport SlamSystem::process(const Frame& frame) {
  // An interrupt (interrupt.h) thrown from inside tracking or mapping leaves the frame half
  // done; undo what it changed, so that the state (and a checkpoint written now) is that of the
  // last completed frame. Tracking changes only counters and appends; mapping changes the map
  // and F in place, so those are copied before (a copy costs ~1% of a mapping step).
  Impl& s = *impl_;
  const size_t frames_before = s.trajectory.size(), keyframes_before = s.keyframes.size();
  const double radius_before = s.scene_radius, loss_before = s.last_loss_per_pixel;
  std::optional<GaussianMap> map_before;
  std::optional<LinearHead> head_before;
  try {
    if (frames_before == 0) map_before = s.map;  // frame 0 seeds the map in track()
    FrameReport report = track(frame);
    if (mapping_due(report.index)) {
      if (!map_before) map_before = s.map;
      if (s.semantics) head_before = s.semantics->head();
      map_into(report);
    }
    return report;
  } catch (const Interrupted&) {
    s.trajectory.resize(frames_before);
    s.keyframes.truncate(keyframes_before);
    s.scene_radius = radius_before;
    s.last_loss_per_pixel = loss_before;
    if (map_before) s.map = std::move(*map_before);
    if (head_before) s.semantics->head() = std::move(*head_before);
    s.last_frame.reset();
    s.last_frame_is_keyframe = false;
    throw;
  }
}

FrameReport SlamSystem::track(const Frame& frame) {
  Impl& s = *impl_;
  const SlamConfig& cfg = s.config;
  const int t = int(s.trajectory.size());
  if (frame.index != t)
    throw Error("SlamSystem: expected frame " + std::to_string(t) + ", got frame " +
                std::to_string(frame.index) + " (frames must come in order)");
  if (frame.intrinsics.width != s.intrinsics.width || frame.intrinsics.height != s.intrinsics.height)
    throw Error("SlamSystem: frame " + std::to_string(t) + " is " +
                std::to_string(frame.intrinsics.width) + "x" + std::to_string(frame.intrinsics.height) +
                ", the system was made for " + std::to_string(s.intrinsics.width) + "x" +
                std::to_string(s.intrinsics.height));

  if (s.semantics && (frame.labels.width != frame.depth.width || frame.labels.height != frame.depth.height))
    throw Error("semantics are on, but frame " + std::to_string(t) +
                (frame.labels.empty() ? " has no label image" : "'s label image has another size than its depth"));
  FrameReport report;
  report.index = t;
  Mat4 pose;
  if (t == 0) {
    // Anchor frame 0 at its ground truth (as the reference), so the estimate lives in the
    // ground-truth frame; identity when there is none.
    pose = frame.gt_camera_to_world ? se3_inverse(*frame.gt_camera_to_world) : Mat4::Identity();
    const uint64_t seed = Random(cfg.seed, 0, Random::kEmbeddings).seed();
    const ClassTree* label_tree = s.label_seeding_tree();
    add_gaussians_from_depth(s.map, frame.color, frame.depth, frame.intrinsics, se3_inverse(pose),
                             nullptr, seed, label_tree ? &frame.labels : nullptr, label_tree);
    if (s.map.empty()) throw Error("frame 0 has no valid depth: nothing to start the map from");
    float max_depth = 0.f;
    for (float d : frame.depth.data) max_depth = std::max(max_depth, d);
    s.scene_radius = max_depth / 3.0;
  } else {
    const Mat4 guess = t >= 2 ? predict_constant_velocity(s.trajectory[t - 2], s.trajectory[t - 1])
                              : s.trajectory[t - 1];
    report.tracking = s.optimizer->track(s.map, frame, guess, *s.rasterizer, cfg.tracking);
    report.tracked = true;
    pose = report.tracking.world_to_camera;
    const double per_pixel = report.tracking.masked_pixels
                                 ? report.tracking.final_loss / double(report.tracking.masked_pixels)
                                 : 0.0;
    if (s.last_loss_per_pixel > 0 && per_pixel > cfg.tracking.loss_jump * s.last_loss_per_pixel) {
      report.loss_jump = true;
      if (!report.tracking.failed) {
        report.tracking.failed = true;
        report.tracking.failure = "tracking loss per pixel jumped " +
                                  std::to_string(per_pixel / s.last_loss_per_pixel).substr(0, 5) +
                                  "x over the previous frame's";
      }
    }
    if (per_pixel > 0) s.last_loss_per_pixel = per_pixel;
  }
  s.trajectory.push_back(pose);

  // Keyframes: frame 0, every keyframe_every-th frame and the second-to-last frame, when they
  // have depth. map_step() leaves this frame out of the keyframes it chooses from: it is in the
  // window as the current frame.
  bool has_depth = false;
  for (float d : frame.depth.data)
    if (d > 0.f) {
      has_depth = true;
      break;
    }
  const bool second_to_last = s.num_frames >= 2 && size_t(t) == s.num_frames - 2;
  s.last_frame_is_keyframe =
      has_depth && (t == 0 || (t + 1) % cfg.mapping.keyframe_every == 0 || second_to_last);
  if (s.last_frame_is_keyframe) {
    s.keyframes.add(Keyframe::from_frame(frame, pose, s.semantics != nullptr));
    report.keyframe = true;
  }
  s.last_frame = frame;
  return report;
}

FrameReport SlamSystem::map_step() {
  FrameReport report;
  map_into(report);
  return report;
}

void SlamSystem::map_into(FrameReport& report) {
  Impl& s = *impl_;
  if (!s.last_frame)
    throw Error(s.trajectory.empty()
                    ? "SlamSystem::map_step: no frame tracked yet (track a frame first)"
                    : "SlamSystem::map_step: no frame tracked since the checkpoint was loaded (a checkpoint "
                      "does not hold the last frame's images; track the next frame first)");
  const Frame& frame = *s.last_frame;
  const SlamConfig& cfg = s.config;
  const MappingConfig& mc = cfg.mapping;
  const int t = frame.index;
  const Mat4& pose = s.trajectory[size_t(t)];
  report.index = t;
  if (t > 0) {
    const uint64_t seed = Random(cfg.seed, uint64_t(t), Random::kEmbeddings).seed();
    report.gaussians_added = slam::densify(s.map, frame, pose, *s.rasterizer, mc, seed, s.label_seeding_tree());
  }
  // The window: up to window - 2 overlapping keyframes at random, the last keyframe before
  // this frame, and the current frame.
  const size_t earlier = s.keyframes.size() - (s.last_frame_is_keyframe ? 1 : 0);
  std::vector<slam::WindowView> window;
  std::vector<size_t> candidates;
  if (earlier > 0) {
    candidates = slam::overlapping_keyframes(s.keyframes.poses(earlier - 1), frame, pose, mc.overlap_pixels,
                                             mc.overlap_border, cfg.seed);
    Random choose(cfg.seed, uint64_t(t), Random::kWindowChoice);
    for (size_t i = 0; i + 1 < candidates.size(); ++i)  // Fisher-Yates: a random subset
      std::swap(candidates[i], candidates[i + choose.below(candidates.size() - i)]);
    candidates.resize(std::min(candidates.size(), size_t(std::max(0, mc.window - 2))));
    candidates.push_back(earlier - 1);
  }
  for (size_t k : candidates) {
    // Spilled keyframes are read back here, for this step only.
    const std::shared_ptr<const Keyframe> held = s.keyframes.get(k);
    const Keyframe& kf = *held;
    window.push_back({kf.color_image(), kf.depth_image(), Camera{kf.intrinsics, kf.world_to_camera},
                      kf.label_image()});
  }
  window.push_back({frame.color, frame.depth, Camera{frame.intrinsics, pose},
                    s.semantics ? frame.labels : ImageI32()});
  MappingConfig step = mc;
  if (t == 0) step.iterations = mc.first_frame_iterations;
  const slam::MappingStats ms = slam::optimize_map(s.map, window, *s.rasterizer, step, s.scene_radius,
                                                   cfg.seed, t, s.semantics.get());
  report.mapped = true;
  report.mapping_iterations = ms.iterations;
  report.gaussians_pruned = ms.pruned;
  report.mapping_seconds = ms.seconds;
  report.gaussians_in_view = ms.in_view;
  report.gaussians_in_map = ms.in_map;
  report.mapping_final_loss = ms.final_loss;
  report.mapping_semantic_loss = ms.semantic_loss;
}

}  // namespace hierslam
