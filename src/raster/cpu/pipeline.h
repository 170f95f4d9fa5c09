#pragma once
// The CPU rasterizer's stages and the buffers between them, in the order a GPU runs them:
//
//   project_gaussians   project + cull, 2D mean, conic, pixel box, tiles touched  (project.cpp)
//   bin_gaussians       exclusive scan -> emit (tile | depth) keys -> radix sort
//                       -> tile ranges                                           (bin.cpp)
//   blend_forward       per tile, front to back                                  (blend_forward.cpp)
//   assign_semantic_rows  numbers the keys of the semantic pixel set's tiles     (semantic_rows.cpp)
//   blend_backward      per tile, back to front, one gradient record per key     (blend_backward.cpp)
//   project_backward    records -> per Gaussian, through the projection to the
//                       map parameters and the pose                              (project_backward.cpp)
//
// The shaders of the Vulkan backend have the same stages and buffers, but no
// assign_semantic_rows: a device record holds its semantic values (see BlendRecords). Every
// stage is a template over the scalar type: float is the engine, double serves the
// finite-difference tests. Projection, binning and project_backward are the same code for both, so what the
// tests prove holds for the float path; the float blends are the row-vectorised kernels of
// blend_rows.h (below), tested against the double templates in every SIMD variant.
#include <cstdint>
#include <vector>

#include <hierslam/image.h>

#include "raster/raster_constants.h"
#include "raster/semantic_pixels.h"

namespace hierslam::cpu {

/// The map's parameters as read-only arrays (N Gaussians, D semantic channels).
template <typename S>
struct GaussianView {
  size_t count = 0;
  int semantic_dims = 0;
  const S* means = nullptr;           // 3N, world frame
  const S* log_radii = nullptr;       // N
  const S* colors = nullptr;          // 3N
  const S* opacity_logits = nullptr;  // N
  const S* semantics = nullptr;       // DN
};

/// Pinhole intrinsics and the world-to-camera transform p_c = R p_w + t.
template <typename S>
struct CameraParams {
  S fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  S R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  S t[3] = {0, 0, 0};
  S near_plane = S(0.05);
  int tiles_x() const { return (width + HS_TILE_SIZE - 1) / HS_TILE_SIZE; }
  int tiles_y() const { return (height + HS_TILE_SIZE - 1) / HS_TILE_SIZE; }
};

/// The point where the EWA Jacobian J is evaluated: the camera-space mean with x/z and y/z
/// clamped to HS_EWA_GUARD_BAND x the image's extent on each side of the principal point, as
/// x_j = clamp(x / z) z, y_j = clamp(y / z) z, with their derivatives (x_j depends on x when
/// not clamped, on z alone when clamped). J = [[fx/z, 0, -fx x_j/z^2], [0, fy/z, -fy y_j/z^2]].
template <typename S>
struct EwaPoint {
  S x, y;              // x_j, y_j
  S dx_dx, dx_dz;      // dx_j/dx, dx_j/dz
  S dy_dy, dy_dz;      // dy_j/dy, dy_j/dz
};

template <typename S>
inline EwaPoint<S> ewa_point(const CameraParams<S>& cam, S x, S y, S z) {
  const S band = S(HS_EWA_GUARD_BAND);
  const S lo_x = -band * (cam.cx + S(0.5)) / cam.fx;
  const S hi_x = band * (S(cam.width) - S(0.5) - cam.cx) / cam.fx;
  const S lo_y = -band * (cam.cy + S(0.5)) / cam.fy;
  const S hi_y = band * (S(cam.height) - S(0.5) - cam.cy) / cam.fy;
  EwaPoint<S> e;
  const S tx = x / z, ty = y / z;
  if (tx < lo_x) e.x = lo_x * z, e.dx_dx = S(0), e.dx_dz = lo_x;
  else if (tx > hi_x) e.x = hi_x * z, e.dx_dx = S(0), e.dx_dz = hi_x;
  else e.x = x, e.dx_dx = S(1), e.dx_dz = S(0);
  if (ty < lo_y) e.y = lo_y * z, e.dy_dy = S(0), e.dy_dz = lo_y;
  else if (ty > hi_y) e.y = hi_y * z, e.dy_dy = S(0), e.dy_dz = hi_y;
  else e.y = y, e.dy_dy = S(1), e.dy_dz = S(0);
  return e;
}

/// Output of project_gaussians, one entry per Gaussian (culled ones have tiles_touched = 0).
template <typename S>
struct Projected {
  std::vector<S> p_cam;     // 3N camera-space mean
  std::vector<S> mean2d;    // 2N pixel coordinates (u, v)
  std::vector<S> cov2d;     // 3N (a, b, c) of [[a, b], [b, c]], dilation included
  std::vector<S> conic;     // 3N (A, B, C) of the inverse: power = A dx^2 / 2 + B dx dy + C dy^2 / 2
  std::vector<S> opacity;   // N sigmoid(logit)
  std::vector<int32_t> pixel_box;      // 4N: x0, y0, x1, y1 (inclusive pixel range inside the image)
  std::vector<uint32_t> tiles_touched;  // N
  size_t visible = 0;
};

/// Output of bin_gaussians: the per-tile depth-sorted lists of Gaussians.
struct TileBins {
  std::vector<uint64_t> offsets;     // N + 1, exclusive scan of tiles_touched (key slots of g)
  std::vector<uint32_t> slot_owner;  // K: Gaussian that emitted key slot s
  std::vector<uint64_t> keys;        // K: (tile << 32) | float bits of depth, sorted
  std::vector<uint32_t> slots;       // K: the key slot of each sorted key
  std::vector<uint64_t> tile_ranges; // 2 * tiles: [begin, end) into keys
  std::vector<uint64_t> sort_scratch;
};

/// What blend_forward writes.
template <typename S>
struct ForwardImages {
  Image<S> color, depth, silhouette, semantics, final_T;
  Image<int32_t> last_index;  // entries of the tile list visited up to the last contributor
  size_t pairs = 0;           // Gaussian-pixel pairs blended
};

/// dL/d(outputs); empty images are zero.
template <typename S>
struct GradImages {
  const Image<S>* color = nullptr;
  const Image<S>* depth = nullptr;
  const Image<S>* silhouette = nullptr;
  const Image<S>* semantics = nullptr;
};

/// What blend_backward finds and project_backward sums: per key slot, dL/d of the 2D
/// quantities the blend read from its Gaussian.
///
/// `fixed` holds kRecordFixed values for every key slot:
///   [0,1] mean2d, [2,3,4] conic (A, B, C), [5] opacity, [6,7,8] colour, [9] depth z
/// `semantics` holds dL/d(embedding), semantic_dims values a row, only for the slots of the
/// semantic pixel set's tiles: a slot elsewhere reads no semantic gradient, and with the set at
/// an eighth of the pixels full-width records were most of the backward pass's memory traffic.
/// `semantic_row[slot]` is the slot's row, or kNoSemanticRow; rows follow slot order, so a
/// Gaussian's rows are consecutive (assign_semantic_rows).
constexpr int kRecordMean2d = 0, kRecordConic = 2, kRecordOpacity = 5, kRecordColor = 6,
              kRecordDepth = 9, kRecordFixed = 10;
constexpr uint32_t kNoSemanticRow = 0xffffffffu;

template <typename S>
struct BlendRecords {
  std::vector<S> fixed;               // K x kRecordFixed
  int semantic_dims = 0;              // values a semantic row; 0: no semantic gradient
  std::vector<uint32_t> semantic_row;  // K when semantic_dims > 0
  std::vector<S> semantics;           // rows x semantic_dims
};

/// dL/d(parameter) in the map's layout, plus the pose twist (translation first).
template <typename S>
struct ParamGradients {
  std::vector<S> means, log_radii, colors, opacity_logits, semantics;
  double pose[6] = {0, 0, 0, 0, 0, 0};
  double blend_ms = 0, project_ms = 0;  // wall time of the two backward stages
};

// ---- stages -------------------------------------------------------------------------------

template <typename S>
void project_gaussians(const GaussianView<S>& g, const CameraParams<S>& cam, Projected<S>& out,
                       int threads);

template <typename S>
void bin_gaussians(const Projected<S>& proj, const CameraParams<S>& cam, TileBins& bins,
                   int threads);

/// `render_semantics` false leaves the semantic image empty; otherwise the semantic channels
/// are blended at the pixels of `semantic_pixels` and 0 elsewhere.
template <typename S>
void blend_forward(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                   const CameraParams<S>& cam, bool render_semantics,
                   const raster::SemanticPixelSet& semantic_pixels, ForwardImages<S>& out,
                   int threads);

/// Numbers the key slots of the tiles in `semantic_pixels` in slot order (`rows[slot]`, the
/// others kNoSemanticRow) and returns their count. A slot's tile is its sorted key's.
template <typename S>
size_t assign_semantic_rows(const TileBins& bins, const CameraParams<S>& cam,
                            const raster::SemanticPixelSet& semantic_pixels, std::vector<uint32_t>& rows,
                            int threads);

/// Fills `records`: every key slot's fixed record and, with a semantic gradient, the semantic
/// rows of the slots in `semantic_pixels`' tiles (each written once). The semantic gradient is
/// read only at the pixels of `semantic_pixels`.
template <typename S>
void blend_backward(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                    const CameraParams<S>& cam, bool semantics_rendered,
                    const raster::SemanticPixelSet& semantic_pixels, const Image<S>& final_T, const Image<int32_t>& last_index,
                    const GradImages<S>& grad, BlendRecords<S>& records, int threads);

// The float blends are the row-vectorized kernels of blend_rows.h (blend_dispatch.cpp); the
// templates in blend_forward.cpp / blend_backward.cpp are the scalar double versions.
template <>
void blend_forward<float>(const GaussianView<float>&, const Projected<float>&, const TileBins&,
                          const CameraParams<float>&, bool, const raster::SemanticPixelSet&,
                          ForwardImages<float>&, int);
template <>
void blend_backward<float>(const GaussianView<float>&, const Projected<float>&, const TileBins&,
                           const CameraParams<float>&, bool, const raster::SemanticPixelSet&,
                           const Image<float>&,
                           const Image<int32_t>&, const GradImages<float>&, BlendRecords<float>&,
                           int);

/// Sums each Gaussian's records (in key-slot order) and chains them through the projection.
template <typename S>
void project_backward(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                      const CameraParams<S>& cam, const BlendRecords<S>& records,
                      ParamGradients<S>& out, int threads);

// ---- the whole passes ----------------------------------------------------------------------

/// What a forward pass keeps for its backward pass besides the images.
template <typename S>
struct ForwardState {
  Projected<S> proj;
  TileBins bins;
  bool semantics_rendered = false;
  raster::SemanticPixelSet semantic_pixels;  // where the semantic channels were blended
  double project_ms = 0, sort_ms = 0, blend_ms = 0;  // wall time of the forward stages
};

/// The semantic channels are blended at the pixels of `semantic_pixels` (every pixel by default).
template <typename S>
void render_forward(const GaussianView<S>& g, const CameraParams<S>& cam, bool render_semantics,
                    int threads, ForwardState<S>& state, ForwardImages<S>& images,
                    const raster::SemanticPixelSet& semantic_pixels = {});

template <typename S>
void render_backward(const GaussianView<S>& g, const CameraParams<S>& cam,
                     const ForwardState<S>& state, const Image<S>& final_T,
                     const Image<int32_t>& last_index, const GradImages<S>& grad,
                     ParamGradients<S>& out, int threads, BlendRecords<S>* records = nullptr);

/// The forward-mode pose pass (pose_jacobian.cpp): per pixel, d(r, g, b, depth, silhouette)/dxi
/// for the left update T_cw <- exp(xi^) T_cw at xi = 0 (translation first), after a forward
/// pass with the same `proj`, `bins` and its `last_index`. `jacobian` becomes W x H x 30,
/// channel-major per pixel: value [6 * channel + k] is d(channel)/dxi_k. Only pixels with
/// x % stride == 0 and y % stride == 0 are computed, the others are 0.
constexpr int kPoseJacobianChannels = 5;
constexpr int kPoseJacobianWidth = 6 * kPoseJacobianChannels;
template <typename S>
void pose_jacobian(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                   const CameraParams<S>& cam, const Image<int32_t>& last_index, int stride,
                   Image<S>& jacobian, int threads, std::vector<S>* tangents_scratch = nullptr);

/// Sorts (tile << 32 | depth bits) keys with their values, stably: by tile (most significant
/// digit, one counting pass) then each tile by depth in parallel. Keys' tiles must be < tiles.
void sort_tile_keys(std::vector<uint64_t>& keys, std::vector<uint32_t>& values, size_t tiles,
                    std::vector<uint64_t>& scratch, int threads);

}  // namespace hierslam::cpu
