// Sort of the (tile | depth) keys with their key slots. The tile bits are sorted first, as the
// most significant digit of a radix sort (one stable counting pass: a bucket per tile), then
// each tile's bucket by depth, tiles in parallel. Within a bucket the slots arrive in
// increasing order, so sorting on (depth, slot) keeps equal depths in slot order: the result
// equals a stable sort of the whole key array, whatever the thread count.
#include <algorithm>

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {
namespace {

/// Sorts n (depth << 32 | slot) words by depth, stably (the slots of one bucket arrive in
/// increasing order, so this is the order of the (depth, slot) pairs). Small buckets by
/// comparison; larger ones by a least-significant-digit radix sort on the 32 depth bits, four
/// 8-bit digits counted in one pass, skipping digits that all keys share. Returns where the
/// sorted words are: `a` or `tmp`.
const uint64_t* sort_by_depth(uint64_t* a, size_t n, std::vector<uint64_t>& tmp) {
  if (n < 96) {
    std::sort(a, a + n);  // (depth, slot) pairs are unique
    return a;
  }
  uint32_t hist[4][256] = {};
  for (size_t i = 0; i < n; ++i) {
    const uint32_t d = uint32_t(a[i] >> 32);
    ++hist[0][d & 255];
    ++hist[1][(d >> 8) & 255];
    ++hist[2][(d >> 16) & 255];
    ++hist[3][d >> 24];
  }
  if (tmp.size() < n) tmp.resize(n);
  uint64_t* src = a;
  uint64_t* dst = tmp.data();
  for (int pass = 0; pass < 4; ++pass) {
    uint32_t* h = hist[pass];
    const int shift = 32 + 8 * pass;
    if (h[(src[0] >> shift) & 255] == n) continue;  // every key has this digit
    uint32_t run = 0;
    for (int d = 0; d < 256; ++d) {
      const uint32_t c = h[d];
      h[d] = run;
      run += c;
    }
    for (size_t i = 0; i < n; ++i) dst[h[(src[i] >> shift) & 255]++] = src[i];
    std::swap(src, dst);
  }
  return src;
}

}  // namespace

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

#pragma omp parallel num_threads(threads)
  {
    std::vector<uint64_t> tmp;
#pragma omp for schedule(dynamic, 16)
    for (long long tt = 0; tt < static_cast<long long>(tiles); ++tt) {
      const size_t t = static_cast<size_t>(tt);
      const uint64_t b = bucket_start[t], e = bucket_start[t + 1];
      const uint64_t* sorted = sort_by_depth(scratch.data() + b, e - b, tmp);
      for (uint64_t k = b; k < e; ++k) {
        keys[k] = (uint64_t(t) << 32) | (sorted[k - b] >> 32);
        values[k] = uint32_t(sorted[k - b]);
      }
    }
  }
}

}  // namespace hierslam::cpu
