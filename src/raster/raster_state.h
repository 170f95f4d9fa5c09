#pragma once
// Base of the backend-private data a forward pass leaves for its backward pass.
#include <hierslam/rasterizer.h>

namespace hierslam {

class RasterState {
 public:
  virtual ~RasterState() = default;
};

}  // namespace hierslam
