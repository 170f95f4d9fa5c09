// Stage 6b (before the backward blend): number the key slots whose tile is in the semantic
// pixel set, in slot order. Only those slots get a semantic record row (pipeline.h
// BlendRecords): with the set at an eighth of the pixels the other seven eighths of the keys
// would otherwise write and sum D zeros each.
#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {

template <typename S>
size_t assign_semantic_rows(const TileBins& bins, const CameraParams<S>& cam,
                            const raster::SemanticPixelSet& semantic_pixels, std::vector<uint32_t>& rows,
                            int threads) {
  const size_t K = bins.slot_owner.size();
  rows.resize(K);
  if (semantic_pixels.every_pixel()) {  // every slot has its row: row = slot
    for (size_t slot = 0; slot < K; ++slot) rows[slot] = uint32_t(slot);
    return K;
  }
  const int tiles = cam.tiles_x() * cam.tiles_y();
  std::vector<uint32_t> tile_in_set(static_cast<size_t>(tiles));  // the set's test once per tile, not per slot
  for (int t = 0; t < tiles; ++t) tile_in_set[size_t(t)] = semantic_pixels.contains_tile(uint32_t(t));
  // Pass 1, per sorted key: 1 at its slot where its tile (the key's high word) is in the set.
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long kk = 0; kk < static_cast<long long>(K); ++kk) {
    const size_t k = static_cast<size_t>(kk);
    rows[bins.slots[k]] = tile_in_set[size_t(bins.keys[k] >> 32)];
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

template size_t assign_semantic_rows<float>(const TileBins&, const CameraParams<float>&,
                                            const raster::SemanticPixelSet&, std::vector<uint32_t>&, int);
template size_t assign_semantic_rows<double>(const TileBins&, const CameraParams<double>&,
                                             const raster::SemanticPixelSet&, std::vector<uint32_t>&, int);

}  // namespace hierslam::cpu
