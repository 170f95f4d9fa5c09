// Stable LSD radix sort of (64-bit key, 32-bit value) pairs, 8 bits a pass. Passes whose digit
// is the same for every key (common in the high tile bits) are skipped.
#include <array>
#include <cstring>

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {

void radix_sort_pairs(std::vector<uint64_t>& keys, std::vector<uint32_t>& values, int key_bits) {
  const size_t n = keys.size();
  if (n < 2) return;
  std::vector<uint64_t> keys_tmp(n);
  std::vector<uint32_t> values_tmp(n);
  const int passes = (key_bits + 7) / 8;
  // All histograms in one read of the keys.
  std::vector<std::array<size_t, 256>> hist(passes);
  for (auto& h : hist) h.fill(0);
  for (size_t i = 0; i < n; ++i)
    for (int p = 0; p < passes; ++p) ++hist[p][(keys[i] >> (8 * p)) & 0xff];

  for (int p = 0; p < passes; ++p) {
    auto& h = hist[p];
    bool single_bucket = false;
    for (size_t b = 0; b < 256; ++b)
      if (h[b] == n) single_bucket = true;
    if (single_bucket) continue;
    size_t sum = 0;
    for (size_t b = 0; b < 256; ++b) {  // exclusive scan: first output slot of each digit
      const size_t c = h[b];
      h[b] = sum;
      sum += c;
    }
    const int shift = 8 * p;
    for (size_t i = 0; i < n; ++i) {
      const size_t dst = h[(keys[i] >> shift) & 0xff]++;
      keys_tmp[dst] = keys[i];
      values_tmp[dst] = values[i];
    }
    keys.swap(keys_tmp);
    values.swap(values_tmp);
  }
}

}  // namespace hierslam::cpu
