#pragma once
// The Vulkan backward pass and pose Jacobian: the adjoint stages of src/raster/cpu/pipeline.h
// on the device, after a forward pass that left its buffers in a VulkanState.
//
//   blend_backward     per tile, back to front: what each key's Gaussian owes (mean2d, conic,
//                      opacity, colour, z, semantics), summed over the tile's pixels either
//                      into per-Gaussian accumulators with atomics (default; float atomics, or
//                      a compare-and-swap loop where the device has none) or into the CPU's per
//                      key slot records (deterministic mode)
//   project_backward   per Gaussian: records (or accumulator) -> through the projection to the
//                      map parameters, plus a per-workgroup tree sum of the pose twists
//   pose_reduce        the workgroups' partial twists -> dL/dxi (translation first)
//
// Modes: deterministic when RasterSettings::deterministic or HIERSLAM_VULKAN_DETERMINISTIC=1
// (bit-identical gradients on every run, at the price of one workgroup barrier per key);
// HIERSLAM_VULKAN_NO_FLOAT_ATOMICS=1 forces the compare-and-swap fallback (tests cover it on
// devices that have float atomics). Both variables are read on every backward call.
//
// The pose Jacobian is the forward-mode pass of cpu/pose_jacobian.cpp on the device:
// pose_tangents (per Gaussian, jvp.glsl) then pose_jacobian (per tile, front to back).
#include <memory>
#include <vector>

#include <hierslam/rasterizer.h>

#include "raster/vulkan/batch.h"
#include "raster/vulkan/device_state.h"

namespace hierslam::vk {

/// dL/d(outputs) already on the device, in the layouts of RenderGradInput's images (null:
/// a zero gradient). A device map optimizer's loss shaders write them.
struct DeviceGradInput {
  const Buffer* color = nullptr;
  const Buffer* depth = nullptr;
  const Buffer* silhouette = nullptr;
  const Buffer* semantics = nullptr;
};

/// Where the backward pass leaves dL/d(parameters) (MapGradients' layouts; semantics only
/// when the forward rendered them) and dL/dxi (6 floats).
struct DeviceGradients {
  const Buffer &means, &log_radii, &colors, &opacity_logits, &semantics, &pose;
};

class BackwardPass {
 public:
  explicit BackwardPass(std::shared_ptr<Context> ctx);
  ~BackwardPass();
  BackwardPass(const BackwardPass&) = delete;
  BackwardPass& operator=(const BackwardPass&) = delete;

  /// dL/d(parameters) and dL/dxi of the pose for the forward pass that left `state`, in the
  /// layout and meaning of the CPU backend's MapGradients; blend_ms and project_ms are the wall
  /// times of the two submissions (grad upload + blend_backward; project_backward + pose_reduce
  /// + download).
  MapGradients run(VulkanState& state, const RenderGradInput& grad, const RasterSettings& settings);

  /// The backward stages recorded into `batch` (not submitted) for output gradients on the
  /// device; the gradients stay there (gradients()). `last_index` is the forward's host image
  /// when the caller has it (null: read from the device, and only on devices that blend in
  /// windows of keys, where the number of windows depends on it).
  void record(Batch& batch, VulkanState& state, const DeviceGradInput& grad,
              const RasterSettings& settings, const std::vector<int32_t>* last_index = nullptr);
  DeviceGradients gradients() const;

  /// The per-pixel pose Jacobian (PoseJacobian) of the forward pass that left `state`.
  PoseJacobian pose_jacobian(VulkanState& state, int stride);

 private:
  Kernel& blend_kernel(bool deterministic, bool cas);
  // The two halves of record(): blend_backward (per tile), then project_backward + pose_reduce.
  void record_blend(Batch& batch, VulkanState& state, const DeviceGradInput& grad,
                    const RasterSettings& settings, const std::vector<int32_t>* last_index);
  void record_project(Batch& batch, VulkanState& state);

  std::shared_ptr<Context> ctx_;
  std::unique_ptr<Kernel> blend_atomic_, blend_cas_, blend_records_;
  Kernel project_, pose_reduce_;
  Batch batch_;
  // dL/d(outputs) uploaded; per key slot records or per Gaussian accumulators; the outputs.
  Buffer grad_color_, grad_depth_, grad_silhouette_, grad_semantics_, sums_;
  Buffer out_means_, out_log_radii_, out_colors_, out_opacity_logits_, out_semantics_;
  Buffer pose_partials_, pose_;
  Buffer pixel_state_;  // T and P per pixel between the passes of the blend
  bool deterministic_ = false;  // the mode of the blend last recorded (project_backward follows it)
  // The pose Jacobian (built on first use).
  std::unique_ptr<Kernel> pose_tangents_, pose_blend_;
  Buffer tangents_, jacobian_;
};

}  // namespace hierslam::vk
