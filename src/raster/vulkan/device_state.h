#pragma once
// What the Vulkan forward pass leaves on the device for the backward pass and the pose
// Jacobian: the resident map and the buffers of the CPU stages (src/raster/cpu/pipeline.h),
// with the same names and layouts, except where a GPU wants 32-bit words:
//
//   map        means 3N, log_radii N, colors 3N, opacity_logits N, semantics D N   (float)
//   projected  p_cam 3N, mean2d 2N, cov2d 3N, conic 3N, opacity N                  (float)
//              pixel_box 4N (int32), tiles_touched N (uint32)
//   bins       offsets N + 1 (uint32: exclusive scan of tiles_touched; offsets[N] = K)
//              keys 2K (uint32 pairs (depth float bits, tile): the memory of the CPU's
//                   uint64 (tile << 32) | depth), sorted
//              slots K, slot_owner K (uint32), tile_ranges 2 x tiles (uint32 [begin, end))
//   images     color W H 3, depth, silhouette, final_T (float), last_index (int32),
//              semantics W H D (float, when rendered), tile_pairs (uint32 per tile)
//
// Buffers are at least as large as these sizes (they grow by doubling); only the prefix is
// meaningful. Culled Gaussians (tiles_touched = 0) have stale projected entries, as on the CPU.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <hierslam/gaussian_map.h>

#include "raster/raster_state.h"
#include "raster/semantic_pixels.h"
#include "raster/vulkan/buffer.h"
#include "raster/vulkan/push_constants.h"

namespace hierslam::vk {

/// The map, resident on the device across calls. sync() compares each buffer with a host
/// shadow of what was last uploaded, 64 KiB chunk by chunk, and uploads only the chunks that
/// differ: re-rendering an unchanged map (tracking iterations) sends nothing; appended
/// Gaussians send only the tail; an optimiser step sends what it changed.
class DeviceMap {
 public:
  static constexpr size_t kChunkBytes = 64 * 1024;
  explicit DeviceMap(std::shared_ptr<Context> ctx);

  /// Makes the device copy equal to `map`.
  void sync(const GaussianMap& map);
  /// Tells sync() that a device kernel changed the device copy of buffer `which` (0 means,
  /// 1 log_radii, 2 colors, 3 opacity_logits, 4 semantics), e.g. a device Adam step: the next
  /// sync() then uploads that buffer whole.
  void invalidate(int which);

  /// Makes `map` equal to the device copy (after device kernels changed it: a device map
  /// optimizer's iterations and prunes); the shadows then describe it, so the next sync() of
  /// the same map sends nothing.
  void download(GaussianMap& map);
  /// After device kernels changed the number of Gaussians in place (a device prune's
  /// compaction, src/train/vulkan/compaction.h): count() becomes `count`, and the shadows no
  /// longer describe the device copy.
  void set_count(size_t count);

  size_t count() const { return count_; }
  int semantic_dims() const { return semantic_dims_; }
  /// Bytes sent by the last sync() and by all of them.
  size_t last_upload_bytes() const { return last_upload_; }
  size_t total_upload_bytes() const { return total_upload_; }

  Buffer means, log_radii, colors, opacity_logits, semantics;

 private:
  struct Shadow {
    std::vector<unsigned char> bytes;  // what the device holds
    bool valid = false;
  };
  size_t sync_buffer(Buffer& buffer, Shadow& shadow, const float* data, size_t floats);

  std::array<Shadow, 5> shadows_;
  size_t count_ = 0;
  int semantic_dims_ = 0;
  size_t last_upload_ = 0, total_upload_ = 0;
};

class VulkanState : public RasterState {
 public:
  VulkanState(std::shared_ptr<Context> ctx, std::shared_ptr<DeviceMap> map);

  std::shared_ptr<Context> ctx;
  std::shared_ptr<DeviceMap> map;  // the map the forward pass rendered (shared, resident)

  // projected (project_gaussians)
  Buffer p_cam, mean2d, cov2d, conic, opacity, pixel_box, tiles_touched;
  // bins (scan, emit_keys, radix_sort, tile_ranges)
  Buffer offsets, slot_owner, keys, slots, tile_ranges;
  // images (blend_forward)
  Buffer color, depth, silhouette, semantics, final_T, last_index, tile_pairs;
  // counters[0] = visible Gaussians
  Buffer counters;

  size_t N = 0;          ///< Gaussians
  int D = 0;             ///< semantic dims of the map
  size_t K = 0;          ///< keys (tile intersections)
  size_t tiles = 0;
  int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
  bool semantics_rendered = false;
  raster::SemanticPixelSet semantic_pixels;  ///< where the semantic channels were blended
  CameraBlock camera;  ///< of the last forward pass
};

}  // namespace hierslam::vk
