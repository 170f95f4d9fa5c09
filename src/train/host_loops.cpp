#include "train/host_loops.h"

#include "core/environment.h"

namespace hierslam::train {

bool host_loops_forced() { return env::flag("HIERSLAM_HOST_LOOPS"); }

}  // namespace hierslam::train
