#pragma once
// Pruning on the device: the keep flags of the prune predicate (shaders/prune_flags.comp),
// their exclusive scan (the new slots), then each per-Gaussian buffer compacted through a
// scratch buffer (shaders/compact.comp), so that the map and Adam's moments shrink without
// leaving the device.
#include <cstdint>
#include <memory>
#include <vector>

#include "raster/vulkan/batch.h"
#include "raster/vulkan/device_state.h"
#include "raster/vulkan/scan.h"

namespace hierslam::vk {

class Compaction {
 public:
  explicit Compaction(std::shared_ptr<Context> ctx);

  /// Computes which of the `count` Gaussians survive the prune predicate (see
  /// train::MapOptimizer::prune) and their new slots, submits, and returns how many survive.
  uint32_t select(const Buffer& means, const Buffer& log_radii, const Buffer& opacity_logits,
                  uint32_t count, float max_opacity_logit, float max_log_radius);
  /// Records the compaction of `buffer` (`stride` floats per Gaussian) by the last select():
  /// the survivors' values move to the front, in order. Nothing is submitted.
  void record(Batch& batch, Buffer& buffer, uint32_t stride);
  /// Records the compaction of every buffer of `map` (whose count() the last select() was
  /// given) and makes its count the survivors'.
  void record_map(Batch& batch, DeviceMap& map);

  /// The last select()'s flags, read back: 1 for each Gaussian it removes.
  std::vector<unsigned char> removed_flags() const;

  uint32_t count() const { return count_; }
  uint32_t kept() const { return kept_; }

 private:
  std::shared_ptr<Context> ctx_;
  Kernel flags_, compact_;
  ScanStage scan_;
  Buffer keep_, offsets_, scratch_;
  uint32_t count_ = 0, kept_ = 0;
};

}  // namespace hierslam::vk
