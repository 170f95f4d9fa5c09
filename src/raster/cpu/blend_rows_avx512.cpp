// The row-vectorized float blends compiled for one instruction set (flags in CMakeLists.txt).
#define HS_SIMD_NAMESPACE avx512
#include "raster/cpu/blend_rows.h"

namespace hierslam::cpu::avx512 {

void forward(const GaussianView<float>& g, const Projected<float>& proj, const TileBins& bins,
             const CameraParams<float>& cam, bool render_semantics, ForwardImages<float>& out,
             int threads) {
  blend_forward_rows(g, proj, bins, cam, render_semantics, out, threads);
}

void backward(const GaussianView<float>& g, const Projected<float>& proj, const TileBins& bins,
              const CameraParams<float>& cam, bool semantics_rendered,
              const Image<float>& final_T, const Image<int32_t>& last_index,
              const GradImages<float>& grad, std::vector<float>& records, int threads) {
  blend_backward_rows(g, proj, bins, cam, semantics_rendered, final_T, last_index, grad,
                      records, threads);
}

}  // namespace hierslam::cpu::avx512
