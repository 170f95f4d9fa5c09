#pragma once
// Failure detection shared by the pose optimizers.
#include <hierslam/tracking.h>

namespace hierslam::tracking {

/// A candidate pose is compared with the best so far only when its mask keeps at least this
/// fraction of the start pose's masked pixels (the Adam and Gauss-Newton trackers' rule: a pose
/// looking past the map's edge explains fewer pixels and would otherwise look better).
constexpr double kMinComparableCoverage = 0.9;

/// Marks `result` failed when too few of the valid-depth pixels are explained by the map
/// (silhouette mask), or when no pose had any masked pixel. The loss-jump test needs the
/// previous frame and is made by the SLAM loop (see TrackingConfig::loss_jump).
inline void check_tracking_result(TrackingResult& result, const TrackingConfig& config) {
  if (result.valid_pixels == 0) {
    result.failed = true;
    result.failure = "the frame has no valid depth";
  } else if (result.masked_pixels == 0) {
    result.failed = true;
    result.failure = "no pixel of the frame is covered by the map";
  } else if (double(result.masked_pixels) < config.min_visible_fraction * double(result.valid_pixels)) {
    result.failed = true;
    result.failure = "only " + std::to_string(100.0 * double(result.masked_pixels) /
                                              double(result.valid_pixels)).substr(0, 4) +
                     " % of the valid pixels are covered by the map";
  }
}

}  // namespace hierslam::tracking
