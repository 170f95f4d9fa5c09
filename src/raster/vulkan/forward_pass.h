#pragma once
// The forward stages on the device (pipeline.h's order): project_gaussians -> scan -> emit_keys
// -> radix sort -> tile_ranges -> blend_forward, then the images back to the host.
//
// Four submissions: (1) project, (2) the scan, after which the host reads the key count K
// (it sizes the key buffers and is RasterStats::intersections), (3) keys, sort and ranges,
// (4) the blend (one dispatch, or on lavapipe one per window of keys of the longest tile list).
// Their wall times are the stage times of RasterStats.
#include <hierslam/rasterizer.h>

#include "raster/vulkan/device_state.h"
#include "raster/vulkan/radix_sort.h"

namespace hierslam::vk {

/// The camera as the shaders' push constants hold it (checked as every backend checks it).
CameraBlock camera_push(const Camera& camera, const RasterSettings& settings);

class ForwardPass {
 public:
  explicit ForwardPass(std::shared_ptr<Context> ctx);

  /// Runs the stages for the map in `state.map` (already synced) and the camera in
  /// `state.camera`, fills `state`'s buffers and counts, and writes the stats of `out` and,
  /// with `download_images`, its images (without, they stay on the device only, and
  /// stats.pairs is left 0: a device loop's iteration). The semantic channels are blended at
  /// the pixels of `semantic_pixels` (RasterSettings::semantic_pixels) and 0 elsewhere.
  void run(VulkanState& state, bool render_semantics, RenderResult& out, bool download_images = true,
           const SemanticPixelSample& semantic_pixels = {});

 private:
  // The stages in run()'s order (each fills the buffers of VulkanState it writes).
  void begin(VulkanState& s, bool render_semantics, const SemanticPixelSample& semantic_pixels);
  void record_project(VulkanState& s);
  uint64_t count_keys(VulkanState& s, uint32_t* visible);
  void record_keys(VulkanState& s);
  void blend(VulkanState& s);
  size_t read_outputs(VulkanState& s, RenderResult& out);
  /// Keys of each tile list blended per dispatch (see blend_forward.comp, "Windows").
  uint32_t blend_window(int render_dims) const;

  std::shared_ptr<Context> ctx_;
  Kernel project_, emit_, ranges_, blend_;
  ScanStage scan_;
  RadixSort sort_;
  Batch batch_;
};

}  // namespace hierslam::vk
