#include <hierslam/error.h>
#include <hierslam/tracking.h>

#include "slam/tracking/optimizers.h"

namespace hierslam {

std::unique_ptr<PoseOptimizer> make_pose_optimizer(const std::string& name) {
  // Each behind the alignment stage, which passes straight through unless TrackingConfig::align.
  if (name == "adam") return tracking::with_alignment_stage(tracking::make_adam_tracker());
  if (name == "ceres") return tracking::with_alignment_stage(tracking::make_ceres_tracker());
  if (name == "gn") return tracking::with_alignment_stage(tracking::make_gn_tracker());
  throw Error("unknown tracking optimizer '" + name + "' (choose adam, ceres or gn)");
}

}  // namespace hierslam
