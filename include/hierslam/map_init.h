#pragma once
// Seeding the map from an RGB-D frame, as the reference does on the first frame and when it
// densifies: one Gaussian per selected pixel with valid depth, at the back-projected point,
// with the pixel's colour, opacity logit 0, radius depth / ((fx + fy) / 2), and a semantic
// embedding drawn uniformly from [0, 1) (or, beyond the reference, the code of the pixel's class).
#include <cstdint>

#include <hierslam/camera.h>
#include <hierslam/gaussian_map.h>
#include <hierslam/image.h>
#include <hierslam/semantics.h>

namespace hierslam {

/// Appends one Gaussian per pixel with depth > 0 where `mask` (W x H, may be null) is non-zero.
/// The semantic values come from a counter-based generator keyed by (seed, pixel index), so the
/// result does not depend on threads. Returns the number added.
///
/// With `labels` (W x H class ids) and `tree` (its dims = the map's semantic_dims()), a
/// Gaussian whose pixel's class id is in the tree starts at that class's code instead
/// (tree.encode: 1 at the slot of its path's node on each level, 0 elsewhere), as its colour
/// starts at the pixel's; pixels of ids the tree does not know stay random. Give both or
/// neither; throws hierslam::Error on a size or width that does not fit.
size_t add_gaussians_from_depth(GaussianMap& map, const ImageF& color, const ImageF& depth,
                                const Intrinsics& intrinsics, const Mat4& camera_to_world,
                                const ImageU8* mask = nullptr, uint64_t seed = 0,
                                const ImageI32* labels = nullptr, const ClassTree* tree = nullptr);

}  // namespace hierslam
