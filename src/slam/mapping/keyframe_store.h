#pragma once
// The keyframes of a run within a memory budget (mapping.keyframe_memory_mb). Every keyframe's
// pose and intrinsics stay in memory (the overlap test needs nothing else); its pixels (colour,
// depth, labels) stay in memory for the newest keyframes only. When the pixels held exceed the
// budget, the oldest in-memory keyframes are written to an append-only spill file and dropped;
// get() reads them back when the mapping window picks them. Oldest-first is enough: the newest
// keyframes are the ones the window always takes (the last keyframe) and most often overlaps,
// and a read-back keyframe is used for one mapping step, so caching it again would only evict
// another. A keyframe's bytes are the same whether it was spilled or not, so a run gives the
// same result, bit for bit, with any budget.
//
// Spill file records, one per spilled keyframe, at offsets kept in memory:
//   "HSKF", int32 keyframe index, uint64 colour / depth / label counts, uint64 checksum of the
//   payload, then the payload: colour bytes, depth floats, label int32s (native byte order).
// The file is scratch for this process (the checkpoint holds every keyframe): it is created
// on the first spill, truncated, and removed when the store is destroyed.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <hierslam/slam.h>

#include "slam/mapping/keyframes.h"

namespace hierslam::slam {

/// mapping.keyframe_memory_mb in bytes (MiB; 0: no budget).
size_t keyframe_budget_bytes(const MappingConfig& config);

class KeyframeStore {
 public:
  /// `budget_bytes`: pixel bytes kept in memory at most (0: no budget, nothing is spilled).
  /// `spill_path`: the spill file; "" means an anonymous temporary file (in the system's
  /// temporary folder, unlinked as soon as it is created, so nothing is left behind).
  explicit KeyframeStore(size_t budget_bytes = 0, std::string spill_path = "");
  ~KeyframeStore();
  KeyframeStore(const KeyframeStore&) = delete;
  KeyframeStore& operator=(const KeyframeStore&) = delete;

  /// Changes the budget; only while the store is empty (throws otherwise).
  void set_budget_bytes(size_t budget_bytes);
  /// Changes the spill file; only before anything was spilled (throws otherwise).
  void set_spill_path(const std::string& path);
  const std::string& spill_path() const { return spill_path_; }
  size_t budget_bytes() const { return budget_bytes_; }

  /// Appends a keyframe, then spills the oldest in-memory ones while over the budget (the new
  /// one too when it alone exceeds it). Throws, naming the file, when writing fails.
  void add(Keyframe keyframe);
  /// Removes the newest keyframes down to `count` (SlamSystem::process undoing an interrupted
  /// frame). Their spill records, if any, are overwritten by the next spills.
  void truncate(size_t count);
  size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  /// The poses of keyframes [0, count): what overlapping_keyframes needs, from memory.
  std::vector<KeyframePose> poses(size_t count) const;
  /// Keyframe `i` with its pixels: shared when in memory, read back from the spill file when
  /// spilled (throws, naming the file, when the record is missing, cut short or corrupt).
  std::shared_ptr<const Keyframe> get(size_t i) const;
  bool spilled(size_t i) const { return i < first_in_memory_; }

  /// Pixel bytes held in memory, and written to the spill file.
  size_t memory_bytes() const { return memory_bytes_; }
  size_t spilled_bytes() const { return spilled_bytes_; }

  /// An empty store with this one's budget, spilling next to this one's file (its name +
  /// ".loading"; a temporary when this one spills to a temporary), to fill and take_over().
  /// load_checkpoint builds the restored keyframes there, so that a checkpoint found corrupt
  /// half way leaves the current keyframes untouched.
  KeyframeStore staging() const;
  /// Replaces this store's keyframes by `other`'s (which must have the same budget), keeping
  /// this store's spill path: other's spill file is renamed onto it.
  void take_over(KeyframeStore&& other);

 private:
  struct Entry {
    KeyframePose pose;
    std::shared_ptr<const Keyframe> pixels;  // null once spilled
    uint64_t color = 0, depth = 0, labels = 0;  // element counts
    uint64_t offset = 0;                         // of its spill record
  };
  void spill_oldest();
  void open_spill_file();
  void close_spill_file();
  [[noreturn]] void corrupt(size_t i, const std::string& what) const;

  size_t budget_bytes_;
  std::string spill_path_;
  bool anonymous_ = false;  // the spill file is an unlinked temporary (its name is for messages)
  int fd_ = -1;
  uint64_t file_bytes_ = 0;
  std::vector<Entry> entries_;
  size_t first_in_memory_ = 0;  // entries before it are spilled: spilling goes oldest first
  size_t memory_bytes_ = 0, spilled_bytes_ = 0;
};

}  // namespace hierslam::slam
