#pragma once
// Half-resolution frames for coarse-to-fine tracking.
#include <vector>

#include <hierslam/dataset.h>

namespace hierslam::tracking {

/// The frame at half resolution, with intrinsics Intrinsics::scaled(0.5) (an odd side rounds
/// up; the last column or row then averages the pixels it has). Output pixel (x, y) covers
/// input pixels 2x..2x+1, 2y..2y+1: colour is their mean; depth is the mean of the valid
/// (> 0) ones and 0 (invalid) when none is. Labels and ground truth are not carried.
Frame downscale_frame(const Frame& frame);

/// levels[0] = the frame itself, levels[l] = downscale_frame(levels[l - 1]), l <= extra_levels.
std::vector<Frame> frame_pyramid(const Frame& frame, int extra_levels);

}  // namespace hierslam::tracking
