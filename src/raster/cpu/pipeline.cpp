// The forward and backward passes as sequences of stages (see pipeline.h).
#include <chrono>

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {
namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

template <typename S>
void render_forward(const GaussianView<S>& g, const CameraParams<S>& cam, bool render_semantics,
                    int threads, ForwardState<S>& state, ForwardImages<S>& images,
                    const raster::SemanticPixelSet& semantic_pixels) {
  auto t0 = Clock::now();
  project_gaussians(g, cam, state.proj, threads);
  state.project_ms = ms_since(t0);
  t0 = Clock::now();
  bin_gaussians(state.proj, cam, state.bins, threads);
  state.sort_ms = ms_since(t0);
  t0 = Clock::now();
  state.semantics_rendered = render_semantics && g.semantic_dims > 0;
  state.semantic_pixels = semantic_pixels;
  // Unrendered embeddings are not even touched (the blend would prefetch them per key).
  GaussianView<S> view = g;
  if (!state.semantics_rendered) view.semantic_dims = 0, view.semantics = nullptr;
  blend_forward(view, state.proj, state.bins, cam, state.semantics_rendered, semantic_pixels, images,
                threads);
  state.blend_ms = ms_since(t0);
}

template <typename S>
void render_backward(const GaussianView<S>& g, const CameraParams<S>& cam,
                     const ForwardState<S>& state, const Image<S>& final_T,
                     const Image<int32_t>& last_index, const GradImages<S>& grad,
                     ParamGradients<S>& out, int threads, BlendRecords<S>* records_scratch) {
  // One record per key slot; a caller that renders every frame passes its buffers to keep.
  BlendRecords<S> local;
  BlendRecords<S>& records = records_scratch ? *records_scratch : local;
  // Without rendered semantic channels their gradient is zero: the records and the reduction
  // then see a map without embeddings (no semantic rows), so that tracking on a semantic map
  // costs what it costs on a plain one. out.semantics stays empty.
  GaussianView<S> view = g;
  if (!state.semantics_rendered) view.semantic_dims = 0, view.semantics = nullptr;
  auto t0 = Clock::now();
  blend_backward(view, state.proj, state.bins, cam, state.semantics_rendered, state.semantic_pixels,
                 final_T, last_index, grad, records, threads);
  const double blend_ms = ms_since(t0);
  t0 = Clock::now();
  project_backward(view, state.proj, state.bins, cam, records, out, threads);
  out.blend_ms = blend_ms;
  out.project_ms = ms_since(t0);
}

#define HS_INSTANTIATE(S)                                                                     \
  template void render_forward<S>(const GaussianView<S>&, const CameraParams<S>&, bool, int,  \
                                  ForwardState<S>&, ForwardImages<S>&,                        \
                                  const raster::SemanticPixelSet&);                           \
  template void render_backward<S>(const GaussianView<S>&, const CameraParams<S>&,            \
                                   const ForwardState<S>&, const Image<S>&,                   \
                                   const Image<int32_t>&, const GradImages<S>&,               \
                                   ParamGradients<S>&, int, BlendRecords<S>*);
HS_INSTANTIATE(float)
HS_INSTANTIATE(double)
#undef HS_INSTANTIATE

}  // namespace hierslam::cpu
