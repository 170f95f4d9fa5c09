// The forward and backward passes as sequences of stages (see pipeline.h).
#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {

template <typename S>
void render_forward(const GaussianView<S>& g, const CameraParams<S>& cam, bool render_semantics,
                    int threads, ForwardState<S>& state, ForwardImages<S>& images) {
  project_gaussians(g, cam, state.proj, threads);
  bin_gaussians(state.proj, cam, state.bins, threads);
  state.semantics_rendered = render_semantics && g.semantic_dims > 0;
  blend_forward(g, state.proj, state.bins, cam, state.semantics_rendered, images, threads);
}

template <typename S>
void render_backward(const GaussianView<S>& g, const CameraParams<S>& cam,
                     const ForwardState<S>& state, const Image<S>& final_T,
                     const Image<int32_t>& last_index, const GradImages<S>& grad,
                     ParamGradients<S>& out, int threads) {
  std::vector<S> records;
  blend_backward(g, state.proj, state.bins, cam, state.semantics_rendered, final_T, last_index,
                 grad, records, threads);
  project_backward(g, state.proj, state.bins, cam, records, out, threads);
}

#define HS_INSTANTIATE(S)                                                                     \
  template void render_forward<S>(const GaussianView<S>&, const CameraParams<S>&, bool, int,  \
                                  ForwardState<S>&, ForwardImages<S>&);                       \
  template void render_backward<S>(const GaussianView<S>&, const CameraParams<S>&,            \
                                   const ForwardState<S>&, const Image<S>&,                   \
                                   const Image<int32_t>&, const GradImages<S>&,               \
                                   ParamGradients<S>&, int);
HS_INSTANTIATE(float)
HS_INSTANTIATE(double)
#undef HS_INSTANTIATE

}  // namespace hierslam::cpu
