// The float blends run the row-vectorized kernels of blend_rows.h, compiled once per
// instruction set; this file picks one at run time.
#include "raster/cpu/blend_dispatch.h"
#include "core/simd_variants.h"

#include <cstdlib>

#include <hierslam/error.h>

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {

#define HS_DECLARE_VARIANT(ns)                                                                 \
  namespace ns {                                                                               \
  void forward(const GaussianView<float>&, const Projected<float>&, const TileBins&,           \
               const CameraParams<float>&, bool, const raster::SemanticPixelSet&,              \
               ForwardImages<float>&, int);                                                    \
  void backward(const GaussianView<float>&, const Projected<float>&, const TileBins&,          \
                const CameraParams<float>&, bool, const raster::SemanticPixelSet&,             \
                const Image<float>&, const Image<int32_t>&, const GradImages<float>&,          \
                BlendRecords<float>&, int);                                                    \
  }
HS_DECLARE_VARIANT(sse2)
#if HS_HAVE_X86_VARIANTS
HS_DECLARE_VARIANT(avx2)
HS_DECLARE_VARIANT(avx512)
#endif
#undef HS_DECLARE_VARIANT

namespace {

struct Variant {
  const char* name;
  decltype(&sse2::forward) forward;
  decltype(&sse2::backward) backward;
};

const std::vector<Variant>& variants() {
  static const std::vector<Variant> all = {
#if HS_HAVE_X86_VARIANTS
      {"avx512", &avx512::forward, &avx512::backward},
      {"avx2", &avx2::forward, &avx2::backward},
#endif
      {"sse2", &sse2::forward, &sse2::backward}};
  return all;
}

const Variant* find(const std::string& name) {
  for (const Variant& v : variants())
    if (name == v.name && simd::supported(name)) return &v;
  return nullptr;
}

const Variant*& current() {
  static const Variant* chosen = find(simd::default_variant());
  return chosen;
}

}  // namespace

std::vector<std::string> available_blend_variants() {
  std::vector<std::string> names;
  for (const Variant& v : variants())
    if (simd::supported(v.name)) names.push_back(v.name);
  return names;
}

std::string blend_variant() { return current()->name; }

void set_blend_variant(const std::string& name) {
  const Variant* v = find(name);
  if (!v) {
    std::string choices;
    for (const std::string& n : available_blend_variants()) choices += (choices.empty() ? "" : ", ") + n;
    throw Error("SIMD variant '" + name + "' is not available on this processor (choose " + choices + ")");
  }
  current() = v;
}

template <>
void blend_forward<float>(const GaussianView<float>& g, const Projected<float>& proj,
                          const TileBins& bins, const CameraParams<float>& cam,
                          bool render_semantics, const raster::SemanticPixelSet& semantic_pixels,
                          ForwardImages<float>& out, int threads) {
  const int W = cam.width, H = cam.height;
  const int D = render_semantics ? g.semantic_dims : 0;
  out.color = Image<float>(W, H, 3);
  out.depth = Image<float>(W, H, 1);
  out.silhouette = Image<float>(W, H, 1);
  out.semantics = D ? Image<float>(W, H, D) : Image<float>();
  out.final_T = Image<float>(W, H, 1);
  out.last_index = Image<int32_t>(W, H, 1);
  current()->forward(g, proj, bins, cam, render_semantics, semantic_pixels, out, threads);
}

template <>
void blend_backward<float>(const GaussianView<float>& g, const Projected<float>& proj,
                           const TileBins& bins, const CameraParams<float>& cam,
                           bool semantics_rendered, const raster::SemanticPixelSet& semantic_pixels,
                           const Image<float>& final_T, const Image<int32_t>& last_index,
                           const GradImages<float>& grad, BlendRecords<float>& records,
                           int threads) {
  current()->backward(g, proj, bins, cam, semantics_rendered, semantic_pixels, final_T, last_index,
                      grad, records, threads);
}

}  // namespace hierslam::cpu

namespace hierslam {

std::vector<std::string> cpu_simd_variants() { return cpu::available_blend_variants(); }
std::string cpu_simd_variant() { return cpu::blend_variant(); }
void set_cpu_simd_variant(const std::string& name) { cpu::set_blend_variant(name); }

}  // namespace hierslam
