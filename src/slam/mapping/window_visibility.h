#pragma once
// Which Gaussians a mapping window can see. A Gaussian that no view of the window renders
// gets no gradient at the first iteration, so Adam (zero moments) leaves it where it is, so it
// stays out of every view: it never changes during the step. optimize_map therefore
// optimises the seen ones only, as a map of their own, and puts them back (same order);
// the result is the whole map's, bit for bit, at the cost of the Gaussians in view.
#include <vector>

#include <hierslam/gaussian_map.h>

#include "slam/mapping/mapper.h"

namespace hierslam::slam {

/// A flag per Gaussian, 1 where some view of `window` may render it: in front of the camera
/// with its 3-sigma box (bounded above as the rasterizers compute it, plus a margin) reaching
/// into the image. Conservative: every Gaussian a rasterizer would bin in some view is flagged
/// (a few outside may be too).
std::vector<unsigned char> seen_by_window(const GaussianMap& map, const std::vector<WindowView>& window);

}  // namespace hierslam::slam
