// Stage 6: per tile, blend front to back. The CPU visits, for each Gaussian of the tile's
// depth-sorted list, only the pixels of its 3-sigma box inside the tile (a GPU visits each
// pixel's list instead); each pixel still sees its Gaussians in depth order, so the result is
// the same as the per-pixel loop. Per-pixel running state lives in small per-tile arrays.
//
// Per pixel: C = sum c_i a_i T_i, D = sum z_i a_i T_i, S = sum a_i T_i, H = sum h_i a_i T_i,
// T_{i+1} = T_i (1 - a_i), stopping before T would drop below 1e-4. H only at the pixels of the
// semantic pixel set (0 elsewhere).
#include <algorithm>
#include <vector>

#include "raster/cpu/pipeline.h"
#include "raster/cpu/splat.h"

namespace hierslam::cpu {

// One function of ~90 lines on purpose: the reference path that shaders/blend_forward.comp is
// read against, in the same order (tile, pixel, key, footprint test, accumulation).
template <typename S>
void blend_forward(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                   const CameraParams<S>& cam, bool render_semantics,
                   const raster::SemanticPixelSet& semantic_pixels, ForwardImages<S>& out,
                   int threads) {
  const int W = cam.width, H = cam.height, tiles_x = cam.tiles_x();
  const int tiles = tiles_x * cam.tiles_y();
  const int D = render_semantics ? g.semantic_dims : 0;
  out.color = Image<S>(W, H, 3);
  out.depth = Image<S>(W, H, 1);
  out.silhouette = Image<S>(W, H, 1);
  out.semantics = D ? Image<S>(W, H, D) : Image<S>();
  out.final_T = Image<S>(W, H, 1);
  out.last_index = Image<int32_t>(W, H, 1);
  size_t pairs = 0;

#pragma omp parallel num_threads(threads) reduction(+ : pairs)
  {
    // Per-tile pixel state, reused across the tiles this thread takes.
    std::vector<S> T(HS_TILE_PIXELS), rgb(3 * HS_TILE_PIXELS), depth(HS_TILE_PIXELS),
        sil(HS_TILE_PIXELS), sem(size_t(D) * HS_TILE_PIXELS);
    std::vector<int32_t> last(HS_TILE_PIXELS);
    std::vector<unsigned char> done(HS_TILE_PIXELS), sampled(HS_TILE_PIXELS);

    // Each tile writes only its own pixels: any schedule gives the same image.
#pragma omp for schedule(dynamic, 8)
    for (int tile = 0; tile < tiles; ++tile) {
      const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
      const int tx1 = std::min(tx0 + HS_TILE_SIZE, W) - 1, ty1 = std::min(ty0 + HS_TILE_SIZE, H) - 1;
      std::fill(T.begin(), T.end(), S(1));
      std::fill(rgb.begin(), rgb.end(), S(0));
      std::fill(depth.begin(), depth.end(), S(0));
      std::fill(sil.begin(), sil.end(), S(0));
      std::fill(sem.begin(), sem.end(), S(0));
      std::fill(last.begin(), last.end(), 0);
      std::fill(done.begin(), done.end(), 0);
      if (D)
        for (int py = ty0; py <= ty1; ++py)
          for (int px = tx0; px <= tx1; ++px)
            sampled[(py - ty0) * HS_TILE_SIZE + (px - tx0)] = semantic_pixels.contains(uint32_t(py * W + px));
      const int tile_pixels = (tx1 - tx0 + 1) * (ty1 - ty0 + 1);
      int pixels_done = 0;

      const uint64_t begin = bins.tile_ranges[2 * tile], end = bins.tile_ranges[2 * tile + 1];
      for (uint64_t k = begin; k < end && pixels_done < tile_pixels; ++k) {
        const uint32_t gi = bins.slot_owner[bins.slots[k]];
        const int32_t* box = &proj.pixel_box[4 * gi];
        const int x0 = std::max(box[0], tx0), x1 = std::min(box[2], tx1);
        const int y0 = std::max(box[1], ty0), y1 = std::min(box[3], ty1);
        const Splat<S> s{proj.mean2d[2 * gi], proj.mean2d[2 * gi + 1], proj.conic[3 * gi],
                         proj.conic[3 * gi + 1], proj.conic[3 * gi + 2], proj.opacity[gi]};
        const S* c = g.colors + 3 * gi;
        const S z = proj.p_cam[3 * gi + 2];
        const S* h = D ? g.semantics + size_t(D) * gi : nullptr;
        const int32_t list_position = int32_t(k - begin) + 1;

        for (int py = y0; py <= y1; ++py)
          for (int px = x0; px <= x1; ++px) {
            const int p = (py - ty0) * HS_TILE_SIZE + (px - tx0);
            if (done[p]) continue;
            S dx, dy, G, alpha;
            bool clamped;
            if (!splat_at(s, S(px), S(py), dx, dy, G, alpha, clamped)) continue;
            const S next_T = T[p] * (S(1) - alpha);
            if (next_T < S(HS_T_MIN)) {  // this Gaussian would saturate the pixel: stop here
              done[p] = 1;
              ++pixels_done;
              continue;
            }
            const S w = alpha * T[p];
            rgb[3 * p + 0] += c[0] * w;
            rgb[3 * p + 1] += c[1] * w;
            rgb[3 * p + 2] += c[2] * w;
            depth[p] += z * w;
            sil[p] += w;
            if (D && sampled[p])
              for (int d = 0; d < D; ++d) sem[size_t(D) * p + d] += h[d] * w;
            T[p] = next_T;
            last[p] = list_position;
            ++pairs;
          }
      }

      for (int py = ty0; py <= ty1; ++py)
        for (int px = tx0; px <= tx1; ++px) {
          const int p = (py - ty0) * HS_TILE_SIZE + (px - tx0);
          for (int ch = 0; ch < 3; ++ch) out.color.at(px, py, ch) = rgb[3 * p + ch];
          out.depth.at(px, py) = depth[p];
          out.silhouette.at(px, py) = sil[p];
          out.final_T.at(px, py) = T[p];
          out.last_index.at(px, py) = last[p];
          for (int d = 0; d < D; ++d) out.semantics.at(px, py, d) = sem[size_t(D) * p + d];
        }
    }
  }
  out.pairs = pairs;
}

template void blend_forward<double>(const GaussianView<double>&, const Projected<double>&,
                                    const TileBins&, const CameraParams<double>&, bool,
                                    const raster::SemanticPixelSet&, ForwardImages<double>&, int);

}  // namespace hierslam::cpu
