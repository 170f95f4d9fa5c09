#pragma once
// The ray caster: one ray per pixel through the pixel centre, nearest hit wins.
#include <vector>

#include <hierslam/camera.h>
#include <hierslam/synth.h>

#include "synth/bvh.h"

namespace hierslam::synth {

/// Colour (texture times shading), depth (camera-space z, not the ray length) and class id of
/// every pixel; depth 0 and label 0 where the ray hits nothing. Rows run in parallel; every
/// pixel is computed on its own, so the result does not depend on the thread count.
SynthView cast_rays(const std::vector<Primitive>& primitives, const Bvh& bvh, const Intrinsics& k,
                    const Mat4& camera_to_world);

}  // namespace hierslam::synth
