// The public CPU backend: adapts GaussianMap and Camera to the float pipeline and back.
#include <omp.h>

#include <chrono>
#include <sstream>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <hierslam/error.h>

#include "raster/cpu/pipeline.h"
#include "raster/input_checks.h"
#include "raster/raster_state.h"

namespace hierslam {
namespace {

class CpuState : public RasterState {
 public:
  cpu::ForwardState<float> forward;
  size_t map_size = 0;
  int width = 0, height = 0;
};

cpu::GaussianView<float> view_of(const GaussianMap& map) {
  cpu::GaussianView<float> v;
  v.count = map.size();
  v.semantic_dims = map.semantic_dims();
  v.means = map.means();
  v.log_radii = map.log_radii();
  v.colors = map.colors();
  v.opacity_logits = map.opacity_logits();
  v.semantics = map.semantics();
  return v;
}

cpu::CameraParams<float> params_of(const Camera& camera, const RasterSettings& settings) {
  raster::check_camera(camera);
  const Intrinsics& k = camera.intrinsics;
  cpu::CameraParams<float> c;
  c.fx = float(k.fx), c.fy = float(k.fy), c.cx = float(k.cx), c.cy = float(k.cy);
  c.width = k.width, c.height = k.height;
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) c.R[3 * r + col] = float(camera.world_to_camera(r, col));
    c.t[r] = float(camera.world_to_camera(r, 3));
  }
  c.near_plane = settings.near_plane;
  return c;
}

int thread_count(const RasterSettings& s) { return s.threads > 0 ? s.threads : omp_get_max_threads(); }

class CpuRasterizer final : public Rasterizer {
 public:
  std::string name() const override { return "cpu"; }

  RenderResult forward(const GaussianMap& map, const Camera& camera,
                       const RasterSettings& settings) override {
    // Reuse the buffers of the last forward pass once its result has been dropped, so that a
    // frame-by-frame loop does not allocate (and page-fault) hundreds of MB every render.
    std::shared_ptr<CpuState> state =
        spare_ && spare_.use_count() == 1 ? spare_ : std::make_shared<CpuState>();
    spare_ = state;
    const auto cam = params_of(camera, settings);
    cpu::ForwardImages<float> images;
    cpu::render_forward(view_of(map), cam, settings.render_semantics, thread_count(settings),
                        state->forward, images,
                        raster::SemanticPixelSet::of(settings.semantic_pixels, cam.width, cam.height));
    state->map_size = map.size();
    state->width = cam.width;
    state->height = cam.height;
    state->blend.final_T = std::move(images.final_T);
    state->blend.last_index = std::move(images.last_index);

    RenderResult r;
    r.color = std::move(images.color);
    r.depth = std::move(images.depth);
    r.silhouette = std::move(images.silhouette);
    r.semantics = std::move(images.semantics);
    r.stats.gaussians = map.size();
    r.stats.visible = state->forward.proj.visible;
    r.stats.intersections = state->forward.bins.keys.size();
    r.stats.pairs = images.pairs;
    r.stats.project_ms = state->forward.project_ms;
    r.stats.sort_ms = state->forward.sort_ms;
    r.stats.blend_ms = state->forward.blend_ms;
    r.state = state;
    return r;
  }

  MapGradients backward(const GaussianMap& map, const Camera& camera,
                        const RasterSettings& settings, const RenderResult& fwd,
                        const RenderGradInput& grad) override {
    const auto* state = dynamic_cast<const CpuState*>(fwd.state.get());
    if (!state) throw Error("rasterizer backward: the forward result is not from the cpu backend");
    const auto cam = params_of(camera, settings);
    if (state->map_size != map.size() || state->width != cam.width || state->height != cam.height)
      throw Error("rasterizer backward: map or image size changed since the forward pass");
    const int W = cam.width, H = cam.height;
    raster::check_grad_image(grad.color, "color", W, H, 3);
    raster::check_grad_image(grad.depth, "depth", W, H, 1);
    raster::check_grad_image(grad.silhouette, "silhouette", W, H, 1);
    if (state->forward.semantics_rendered)
      raster::check_grad_image(grad.semantics, "semantics", W, H, map.semantic_dims());

    cpu::GradImages<float> g;
    g.color = &grad.color;
    g.depth = &grad.depth;
    g.silhouette = &grad.silhouette;
    g.semantics = &grad.semantics;
    cpu::ParamGradients<float> pg;
    cpu::render_backward(view_of(map), cam, state->forward, state->blend.final_T, state->blend.last_index, g, pg,
                         thread_count(settings), &records_);
    MapGradients out;
    out.means = std::move(pg.means);
    out.log_radii = std::move(pg.log_radii);
    out.colors = std::move(pg.colors);
    out.opacity_logits = std::move(pg.opacity_logits);
    out.semantics = std::move(pg.semantics);
    for (int k = 0; k < 6; ++k) out.pose[k] = pg.pose[k];
    out.blend_ms = pg.blend_ms;
    out.project_ms = pg.project_ms;
    return out;
  }

  PoseJacobian pose_jacobian(const GaussianMap& map, const Camera& camera,
                             const RasterSettings& settings, const RenderResult& fwd,
                             int stride) override {
    const auto* state = dynamic_cast<const CpuState*>(fwd.state.get());
    if (!state) throw Error("rasterizer pose_jacobian: the forward result is not from the cpu backend");
    const auto cam = params_of(camera, settings);
    if (state->map_size != map.size() || state->width != cam.width || state->height != cam.height)
      throw Error("rasterizer pose_jacobian: map or image size changed since the forward pass");
    if (stride < 1) throw Error("rasterizer pose_jacobian: stride must be >= 1");
    const auto t0 = std::chrono::steady_clock::now();
    PoseJacobian out;
    out.stride = stride;
    cpu::pose_jacobian(view_of(map), state->forward.proj, state->forward.bins, cam, state->blend.last_index,
                       stride, out.image, thread_count(settings), &tangents_);
    out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }

 private:
  std::shared_ptr<CpuState> spare_;
  cpu::BlendRecords<float> records_;
  std::vector<float> tangents_;
};

}  // namespace

namespace {
// Every forward returns fresh images and every backward fresh gradient arrays (the interface
// hands them over by value). glibc serves blocks above its mmap threshold (at most 32 MB) with
// a fresh mmap each time, so a semantic image or gradient (D = 26: 85 MB) page-faults every
// call: ~35 ms per 85 MB here, against ~9 ms to zero reused heap memory. Keep such blocks in
// the heap once freed, so the next frame's identical allocation reuses them. Process-wide, set
// once, when the first CPU rasterizer is made.
void keep_large_blocks_in_heap() {
#if defined(__GLIBC__)
  static const bool done = [] {
    constexpr int kBytes = 1 << 30;
    mallopt(M_MMAP_THRESHOLD, kBytes);
    mallopt(M_TRIM_THRESHOLD, kBytes);
    return true;
  }();
  (void)done;
#endif
}
}  // namespace

std::unique_ptr<Rasterizer> make_cpu_rasterizer() {
  keep_large_blocks_in_heap();
  return std::make_unique<CpuRasterizer>();
}

}  // namespace hierslam
