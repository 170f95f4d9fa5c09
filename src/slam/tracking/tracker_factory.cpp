#include <hierslam/error.h>
#include <hierslam/tracking.h>

#include "slam/tracking/optimizers.h"

namespace hierslam {

std::unique_ptr<PoseOptimizer> make_pose_optimizer(const std::string& name) {
  if (name == "adam") return tracking::make_adam_tracker();
  if (name == "ceres") return tracking::make_ceres_tracker();
  throw Error("unknown tracking optimizer '" + name + "' (choose adam or ceres)");
}

}  // namespace hierslam
