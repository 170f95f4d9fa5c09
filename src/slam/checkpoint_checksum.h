#pragma once
// The checkpoint file's checksum (checkpoint.cpp): FNV-1a over every byte before the trailer,
// the trailer being the 64-bit sum and the 8-byte magic. Here so that the tests and the fuzz
// harness can re-seal a file they damaged on purpose and so reach the parser behind the check.
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace hierslam::slam {

/// FNV-1a, 64 bits: no table, fast enough for a checkpoint (~1 GB/s), and any flipped byte
/// changes it.
class Checksum {
 public:
  void add(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * 0x100000001b3ull;
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;
};

/// Bytes of the trailer: the checksum, then the magic.
constexpr size_t kCheckpointTrailerBytes = sizeof(uint64_t) + 8;

/// Writes the checksum of bytes[0, size - trailer) into the trailer of a whole checkpoint file
/// held in memory (for tests and fuzzing only). Does nothing to a buffer shorter than a trailer.
inline void reseal_checkpoint(char* bytes, size_t size) {
  if (size < kCheckpointTrailerBytes) return;
  Checksum sum;
  sum.add(bytes, size - kCheckpointTrailerBytes);
  const uint64_t v = sum.value();
  std::memcpy(bytes + size - kCheckpointTrailerBytes, &v, sizeof v);
}

}  // namespace hierslam::slam
