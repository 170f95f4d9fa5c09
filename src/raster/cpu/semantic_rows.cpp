// Stage 6b (before the backward blend): number the key slots whose tile is in the semantic
// pixel set, in slot order. Only those slots get a semantic record row (pipeline.h
// BlendRecords): with the set at an eighth of the pixels the other seven eighths of the keys
// would otherwise write and sum D zeros each.
#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {

template <typename S>
size_t assign_semantic_rows(const Projected<S>& proj, const TileBins& bins, const CameraParams<S>& cam,
                            const raster::SemanticPixelSet& semantic_pixels, std::vector<uint32_t>& rows,
                            int threads) {
  const size_t N = proj.tiles_touched.size(), K = bins.slot_owner.size();
  rows.resize(K);
  if (semantic_pixels.every_pixel()) {  // every slot has its row: row = slot
    for (size_t slot = 0; slot < K; ++slot) rows[slot] = uint32_t(slot);
    return K;
  }
  const int tiles_x = cam.tiles_x(), tiles = tiles_x * cam.tiles_y();
  std::vector<uint32_t> tile_in_set(static_cast<size_t>(tiles));  // the set's test once per tile, not per slot
  for (int t = 0; t < tiles; ++t) tile_in_set[size_t(t)] = semantic_pixels.contains_tile(uint32_t(t));
  // Pass 1, per Gaussian: 1 where the slot's tile is in the set. Slots run over the pixel
  // box's tiles row by row, as bin_gaussians emitted them.
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long ii = 0; ii < static_cast<long long>(N); ++ii) {
    const size_t i = static_cast<size_t>(ii);
    if (!proj.tiles_touched[i]) continue;
    const int32_t* box = &proj.pixel_box[4 * i];
    uint64_t slot = bins.offsets[i];
    for (int ty = box[1] / HS_TILE_SIZE; ty <= box[3] / HS_TILE_SIZE; ++ty)
      for (int tx = box[0] / HS_TILE_SIZE; tx <= box[2] / HS_TILE_SIZE; ++tx, ++slot)
        rows[slot] = tile_in_set[size_t(ty * tiles_x + tx)];
  }
  // Pass 2: the flags' running count gives the rows; without a branch, which a set of random
  // tiles would mispredict at every other flag change.
  uint32_t next = 0;
  for (size_t slot = 0; slot < K; ++slot) {
    const uint32_t in = rows[slot];
    rows[slot] = in ? next : kNoSemanticRow;
    next += in;
  }
  return next;
}

template size_t assign_semantic_rows<float>(const Projected<float>&, const TileBins&, const CameraParams<float>&,
                                            const raster::SemanticPixelSet&, std::vector<uint32_t>&, int);
template size_t assign_semantic_rows<double>(const Projected<double>&, const TileBins&, const CameraParams<double>&,
                                             const raster::SemanticPixelSet&, std::vector<uint32_t>&, int);

}  // namespace hierslam::cpu
