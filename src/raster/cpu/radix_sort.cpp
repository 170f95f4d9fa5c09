// Sort of the (tile | depth) keys with their key slots. The tile bits are sorted first, as the
// most significant digit of a radix sort (one stable counting pass: a bucket per tile), then
// each tile's bucket by depth, tiles in parallel. Within a bucket the slots arrive in
// increasing order, so sorting on (depth, slot) keeps equal depths in slot order: the result
// equals a stable sort of the whole key array, whatever the thread count.
#include <algorithm>

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {

void sort_tile_keys(std::vector<uint64_t>& keys, std::vector<uint32_t>& values, size_t tiles,
                    std::vector<uint64_t>& scratch, int threads) {
  const size_t n = keys.size();
  // Stable parallel counting pass: chunk c of the input counts its keys per tile; bucket t of
  // chunk c starts after bucket t of every earlier chunk, so the scatter keeps input order.
  const int chunks = std::max(1, std::min(threads, int(n / 65536) + 1));
  std::vector<uint64_t> counts(size_t(chunks) * tiles, 0);  // [chunk][tile]
  const auto chunk_begin = [&](int c) { return n * size_t(c) / size_t(chunks); };
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int c = 0; c < chunks; ++c) {
    uint64_t* cnt = &counts[size_t(c) * tiles];
    for (size_t i = chunk_begin(c); i < chunk_begin(c + 1); ++i) ++cnt[keys[i] >> 32];
  }
  std::vector<uint64_t> bucket_start(tiles + 1, 0);
  uint64_t running = 0;
  for (size_t t = 0; t < tiles; ++t) {
    bucket_start[t] = running;
    for (int c = 0; c < chunks; ++c) {
      const uint64_t cnt = counts[size_t(c) * tiles + t];
      counts[size_t(c) * tiles + t] = running;  // now: where chunk c writes its first key of t
      running += cnt;
    }
  }
  bucket_start[tiles] = running;

  // The low word of the tile's keys becomes (depth << 32) | slot.
  scratch.resize(n);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int c = 0; c < chunks; ++c) {
    uint64_t* cursor = &counts[size_t(c) * tiles];
    for (size_t i = chunk_begin(c); i < chunk_begin(c + 1); ++i)
      scratch[cursor[keys[i] >> 32]++] = (keys[i] << 32) | values[i];
  }

#pragma omp parallel for num_threads(threads) schedule(dynamic, 16)
  for (long long tt = 0; tt < static_cast<long long>(tiles); ++tt) {
    const size_t t = static_cast<size_t>(tt);
    const uint64_t b = bucket_start[t], e = bucket_start[t + 1];
    std::sort(scratch.begin() + b, scratch.begin() + e);  // (depth, slot) pairs are unique
    for (uint64_t k = b; k < e; ++k) {
      keys[k] = (uint64_t(t) << 32) | (scratch[k] >> 32);
      values[k] = uint32_t(scratch[k]);
    }
  }
}

}  // namespace hierslam::cpu
