// Stage 7: per tile, walk the list back to front and write, for every key slot, dL/d of what
// the blend read from that Gaussian (2D mean, conic, opacity, colour, z, semantics).
//
// Each pixel rebuilds its transmittance from the final T by dividing by (1 - a_i) and keeps,
// per channel k, the suffix sum s_k = sum_{j > i} f_jk a_j T_j. For O_k = sum_i f_ik a_i T_i:
//   dO_k/df_ik = a_i T_i
//   dO_k/da_i  = f_ik T_i - s_k / (1 - a_i)
// with f_i = (colour, z, 1, semantics), the semantics only at the pixels of the semantic pixel
// set (the forward blend rendered them there alone). Every key slot belongs to one tile, so records are
// written without races and summed per Gaussian later in a fixed order; the semantic part only
// for the slots of the set's tiles (pipeline.h BlendRecords).
#include <algorithm>
#include <vector>

#include "raster/cpu/pipeline.h"
#include "raster/cpu/splat.h"

namespace hierslam::cpu {

// One function of ~105 lines on purpose: this is the reference path (double and float) that
// shaders/blend_backward.comp is read against, stage for stage: the tile loop, the pixel walk
// back from final T and the per-key sums appear in the same order in both.
template <typename S>
void blend_backward(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                    const CameraParams<S>& cam, bool semantics_rendered,
                    const raster::SemanticPixelSet& semantic_pixels, const Image<S>& final_T,
                    const Image<int32_t>& last_index, const GradImages<S>& grad,
                    BlendRecords<S>& records, int threads) {
  const int W = cam.width, H = cam.height, tiles_x = cam.tiles_x();
  const int tiles = tiles_x * cam.tiles_y();
  const int D = semantics_rendered ? g.semantic_dims : 0;
  const int C = 5 + D;  // channels: r g b, depth, silhouette, semantics
  const auto present = [](const Image<S>* im) { return im && !im->empty(); };
  const bool has_sem_grad = D && present(grad.semantics);
  records.fixed.resize(bins.keys.size() * size_t(kRecordFixed));
  records.semantic_dims = has_sem_grad ? D : 0;
  const size_t semantic_rows =
      has_sem_grad ? assign_semantic_rows(bins, cam, semantic_pixels, records.semantic_row, threads) : 0;
  records.semantics.resize(semantic_rows * size_t(records.semantic_dims));

#pragma omp parallel num_threads(threads)
  {
    std::vector<S> T(HS_TILE_PIXELS), suffix(size_t(C) * HS_TILE_PIXELS),
        dL_dout(size_t(C) * HS_TILE_PIXELS);
    std::vector<int32_t> last(HS_TILE_PIXELS);
    std::vector<S> rec(kRecordFixed), rec_sem(D);

#pragma omp for schedule(dynamic, 8)
    for (int tile = 0; tile < tiles; ++tile) {
      const uint64_t begin = bins.tile_ranges[2 * tile], end = bins.tile_ranges[2 * tile + 1];
      if (begin == end) continue;
      const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
      const int tx1 = std::min(tx0 + HS_TILE_SIZE, W) - 1, ty1 = std::min(ty0 + HS_TILE_SIZE, H) - 1;
      const bool tile_semantics = has_sem_grad && semantic_pixels.contains_tile(uint32_t(tile));
      std::fill(suffix.begin(), suffix.end(), S(0));
      std::fill(dL_dout.begin(), dL_dout.end(), S(0));
      std::fill(last.begin(), last.end(), 0);
      for (int py = ty0; py <= ty1; ++py)
        for (int px = tx0; px <= tx1; ++px) {
          const int p = (py - ty0) * HS_TILE_SIZE + (px - tx0);
          T[p] = final_T.at(px, py);
          last[p] = last_index.at(px, py);
          S* dl = &dL_dout[size_t(C) * p];
          if (present(grad.color))
            for (int ch = 0; ch < 3; ++ch) dl[ch] = grad.color->at(px, py, ch);
          if (present(grad.depth)) dl[3] = grad.depth->at(px, py);
          if (present(grad.silhouette)) dl[4] = grad.silhouette->at(px, py);
          if (tile_semantics)
            for (int d = 0; d < D; ++d) dl[5 + d] = grad.semantics->at(px, py, d);
        }

      for (uint64_t k = end; k-- > begin;) {
        const uint32_t slot = bins.slots[k];
        const uint32_t gi = bins.slot_owner[slot];
        const int32_t* box = &proj.pixel_box[4 * gi];
        const int x0 = std::max(box[0], tx0), x1 = std::min(box[2], tx1);
        const int y0 = std::max(box[1], ty0), y1 = std::min(box[3], ty1);
        const Splat<S> s{proj.mean2d[2 * gi], proj.mean2d[2 * gi + 1], proj.conic[3 * gi],
                         proj.conic[3 * gi + 1], proj.conic[3 * gi + 2], proj.opacity[gi]};
        const S* c = g.colors + 3 * gi;
        const S z = proj.p_cam[3 * gi + 2];
        const S* h = D ? g.semantics + size_t(g.semantic_dims) * gi : nullptr;
        const int32_t list_position = int32_t(k - begin);  // 0-based; contributes if < last
        std::fill(rec.begin(), rec.end(), S(0));
        std::fill(rec_sem.begin(), rec_sem.end(), S(0));

        for (int py = y0; py <= y1; ++py)
          for (int px = x0; px <= x1; ++px) {
            const int p = (py - ty0) * HS_TILE_SIZE + (px - tx0);
            if (list_position >= last[p]) continue;
            S dx, dy, G, alpha;
            bool clamped;
            if (!splat_at(s, S(px), S(py), dx, dy, G, alpha, clamped)) continue;
            const S one_minus_alpha = S(1) - alpha;
            const S T_i = T[p] / one_minus_alpha;  // transmittance in front of this Gaussian
            const S w = alpha * T_i;
            S* sfx = &suffix[size_t(C) * p];
            const S* dl = &dL_dout[size_t(C) * p];

            // dL/dalpha = sum_k dL/dO_k (f_k T_i - s_k / (1 - alpha))
            S dL_dalpha = S(0);
            const S f_fixed[5] = {c[0], c[1], c[2], z, S(1)};
            for (int ch = 0; ch < 5; ++ch) {
              dL_dalpha += dl[ch] * (f_fixed[ch] * T_i - sfx[ch] / one_minus_alpha);
              sfx[ch] += f_fixed[ch] * w;
            }
            for (int d = 0; d < D; ++d) {
              dL_dalpha += dl[5 + d] * (h[d] * T_i - sfx[5 + d] / one_minus_alpha);
              sfx[5 + d] += h[d] * w;
            }
            T[p] = T_i;

            // dO_k/df_k = w: colour, z and semantics.
            rec[kRecordColor + 0] += w * dl[0];
            rec[kRecordColor + 1] += w * dl[1];
            rec[kRecordColor + 2] += w * dl[2];
            rec[kRecordDepth] += w * dl[3];
            for (int d = 0; d < D; ++d) rec_sem[d] += w * dl[5 + d];

            // alpha = o G, G = exp(-power): a clamped alpha has no gradient.
            if (clamped) continue;
            rec[kRecordOpacity] += dL_dalpha * G;
            const S dL_dpower = -dL_dalpha * alpha;
            // power = A dx^2 / 2 + B dx dy + C dy^2 / 2, dx = u - px, dy = v - py
            rec[kRecordMean2d + 0] += dL_dpower * (s.A * dx + s.B * dy);
            rec[kRecordMean2d + 1] += dL_dpower * (s.C * dy + s.B * dx);
            rec[kRecordConic + 0] += dL_dpower * S(0.5) * dx * dx;
            rec[kRecordConic + 1] += dL_dpower * dx * dy;
            rec[kRecordConic + 2] += dL_dpower * S(0.5) * dy * dy;
          }
        std::copy(rec.begin(), rec.end(), records.fixed.begin() + size_t(slot) * kRecordFixed);
        if (tile_semantics)
          std::copy(rec_sem.begin(), rec_sem.end(),
                    records.semantics.begin() + size_t(records.semantic_row[slot]) * size_t(D));
      }
    }
  }
}

template void blend_backward<double>(const GaussianView<double>&, const Projected<double>&,
                                     const TileBins&, const CameraParams<double>&, bool,
                                     const raster::SemanticPixelSet&, const Image<double>&, const Image<int32_t>&,
                                     const GradImages<double>&, BlendRecords<double>&, int);

}  // namespace hierslam::cpu
