#include "slam/host_loops.h"

#include <cstdlib>
#include <cstring>

namespace hierslam::slam {

bool host_loops_forced() {
  const char* v = std::getenv("HIERSLAM_HOST_LOOPS");
  return v && *v && std::strcmp(v, "0") != 0;
}

}  // namespace hierslam::slam
