// Stages 2-5: exclusive scan of the tiles each Gaussian touches -> one (tile | depth) key per
// (tile, Gaussian) pair -> radix sort -> each tile's [begin, end) range of the sorted keys.
// Keys of one Gaussian are emitted in its key slots offsets[g] .. offsets[g+1]-1; the sort is
// stable, so equal depths keep the Gaussians' index order and the result is deterministic.
#include <cstring>
#include <limits>
#include <string>

#include <hierslam/error.h>

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {
namespace {

// Positive floats order as their bit patterns; depth >= near plane > 0 here.
inline uint32_t depth_bits(float depth) {
  uint32_t bits;
  std::memcpy(&bits, &depth, sizeof bits);
  return bits;
}

}  // namespace

template <typename S>
void bin_gaussians(const Projected<S>& proj, const CameraParams<S>& cam, TileBins& bins,
                   int threads) {
  const size_t N = proj.tiles_touched.size();
  const int tiles_x = cam.tiles_x(), tiles_y = cam.tiles_y();
  const size_t tiles = size_t(tiles_x) * tiles_y;

  // Exclusive scan (64-bit: large maps overflow 32-bit intersection counts).
  bins.offsets.resize(N + 1);
  uint64_t total = 0;
  for (size_t i = 0; i < N; ++i) {
    bins.offsets[i] = total;
    total += proj.tiles_touched[i];
  }
  bins.offsets[N] = total;
  if (total > std::numeric_limits<uint32_t>::max())
    throw Error("rasterizer: " + std::to_string(total) +
                " tile intersections exceed the 2^32 key slots of one frame");

  bins.keys.resize(total);
  bins.slots.resize(total);
  bins.slot_owner.resize(total);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long ii = 0; ii < static_cast<long long>(N); ++ii) {
    const size_t i = static_cast<size_t>(ii);
    if (!proj.tiles_touched[i]) continue;
    const int32_t* box = &proj.pixel_box[4 * i];
    const uint64_t depth = depth_bits(float(proj.p_cam[3 * i + 2]));
    uint64_t slot = bins.offsets[i];
    for (int ty = box[1] / HS_TILE_SIZE; ty <= box[3] / HS_TILE_SIZE; ++ty)
      for (int tx = box[0] / HS_TILE_SIZE; tx <= box[2] / HS_TILE_SIZE; ++tx, ++slot) {
        const uint64_t tile = uint64_t(ty) * tiles_x + tx;
        bins.keys[slot] = (tile << 32) | depth;
        bins.slots[slot] = uint32_t(slot);
        bins.slot_owner[slot] = uint32_t(i);
      }
  }

  sort_tile_keys(bins.keys, bins.slots, tiles, bins.sort_scratch, threads);

  bins.tile_ranges.assign(2 * tiles, 0);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long kk = 0; kk < static_cast<long long>(total); ++kk) {
    const size_t k = static_cast<size_t>(kk);
    const uint64_t tile = bins.keys[k] >> 32;
    if (k == 0 || (bins.keys[k - 1] >> 32) != tile) bins.tile_ranges[2 * tile] = k;
    if (k + 1 == total || (bins.keys[k + 1] >> 32) != tile) bins.tile_ranges[2 * tile + 1] = k + 1;
  }
}

template void bin_gaussians<float>(const Projected<float>&, const CameraParams<float>&, TileBins&, int);
template void bin_gaussians<double>(const Projected<double>&, const CameraParams<double>&, TileBins&, int);

}  // namespace hierslam::cpu
