#pragma once
// The state of a SlamSystem (shared by system.cpp and checkpoint.cpp).
#include <memory>
#include <optional>
#include <vector>

#include <hierslam/slam.h>

#include "slam/mapping/keyframe_store.h"

namespace hierslam {

struct SlamSystem::Impl {
  SlamConfig config;
  Intrinsics intrinsics;
  std::unique_ptr<Rasterizer> rasterizer;
  std::unique_ptr<PoseOptimizer> optimizer;
  size_t num_frames = 0;
  GaussianMap map;
  std::vector<Mat4> trajectory;           // world-to-camera per frame
  slam::KeyframeStore keyframes;          // within mapping.keyframe_memory_mb, the rest spilled
  double scene_radius = 0;                // max depth of frame 0 / 3
  double last_loss_per_pixel = 0;         // for the loss-jump test
  std::unique_ptr<SemanticTrainer> semantics;  // null without semantics
  // The last tracked frame, kept for map_step(); not in checkpoints (its images would double them).
  std::optional<Frame> last_frame;
  bool last_frame_is_keyframe = false;  // track() added it as the newest keyframe

  // The tree new embeddings are seeded from (mapping.semantic_init "labels"), null otherwise.
  const ClassTree* label_seeding_tree() const {
    return semantics && config.mapping.semantic_init == "labels" ? &semantics->tree() : nullptr;
  }
};

}  // namespace hierslam
