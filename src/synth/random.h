#pragma once
// A tiny seeded random source for the generator. The standard <random> distributions are not
// specified bit for bit (libstdc++ and libc++ differ), so the scene and the trajectory draw from
// this instead: SplitMix64, with uniform doubles built from the top 53 bits.
#include <cstdint>

namespace hierslam::synth {

class SeededRandom {
 public:
  explicit SeededRandom(uint64_t seed) : state_(seed) {}

  uint64_t next_u64() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0); }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n).
  int index(int n) { return static_cast<int>(next_u64() % static_cast<uint64_t>(n)); }
  bool chance(double p) { return uniform() < p; }

 private:
  uint64_t state_;
};

/// Mixes two values into one well-spread 64-bit hash (used for per-object texture seeds and the
/// lattice of the value noise).
inline uint64_t hash_mix(uint64_t a, uint64_t b) {
  SeededRandom r(a * 0xD6E8FEB86659FD93ull ^ (b + 0x9E3779B97F4A7C15ull));
  return r.next_u64();
}

}  // namespace hierslam::synth
