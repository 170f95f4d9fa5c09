#pragma once
// Random choices of the SLAM loop, drawn from a counter-based generator keyed by
// (seed, frame, purpose): no state carries over between frames, so a resumed run draws the
// same numbers as an uninterrupted one.
#include <cstdint>

namespace hierslam::slam {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

class Random {
 public:
  enum Purpose : uint64_t { kWindowPixels = 1, kWindowChoice = 2, kMappingFrames = 3, kEmbeddings = 4, kSemanticPixels = 5 };
  Random(uint64_t seed, uint64_t frame, Purpose purpose)
      : state_(splitmix64(splitmix64(seed) ^ splitmix64(frame * 8 + purpose))) {}
  uint64_t next() { return splitmix64(state_++); }
  /// Uniform in [0, n).
  uint64_t below(uint64_t n) { return n ? next() % n : 0; }
  /// A seed for another generator.
  uint64_t seed() { return next(); }

 private:
  uint64_t state_;
};

}  // namespace hierslam::slam
