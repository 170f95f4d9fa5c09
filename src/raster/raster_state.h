#pragma once
// Base of the backend-private data a forward pass leaves for its backward pass.
#include <hierslam/error.h>
#include <hierslam/image.h>
#include <hierslam/rasterizer.h>

namespace hierslam {

/// The forward blend's per-pixel record, from which the backward pass and the pose Jacobian
/// walk each pixel's list back (every backend keeps it, on the host; the tests compare
/// backends by it).
struct BlendRecord {
  ImageF final_T;       ///< W x H x 1, transmittance after the last contributor
  ImageI32 last_index;  ///< W x H x 1, entries of the pixel's tile list visited (0 = none)
};

class RasterState {
 public:
  virtual ~RasterState() = default;
  BlendRecord blend;
};

/// The blend record of a forward result; throws when the result has no state.
inline const BlendRecord& blend_record(const RenderResult& forward) {
  if (!forward.state) throw Error("blend_record: the render has no forward state");
  return forward.state->blend;
}

}  // namespace hierslam
