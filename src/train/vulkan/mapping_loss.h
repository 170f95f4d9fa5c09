#pragma once
// The mapping loss and its gradient on the device, so that a mapping iteration can stay on the
// Vulkan device: the twin of the CPU's depth_l1_loss + l1_loss + mean_ssim (src/losses/),
// combined as src/slam/mapping/optimize_map.cpp does. Three kernels, recorded into the
// caller's batch:
//   mapping_loss_forward   per 16 x 16 tile: depth L1 and grad_depth, colour L1, SSIM's
//                          statistics (row + column pass in shared memory), S and the three
//                          coefficients of its adjoint per pixel and channel, and the tile's
//                          partial sums; without SSIM it writes grad_color (L1 only);
//   mapping_loss_backward  (with SSIM) per tile: the window over the coefficients (G is its
//                          own adjoint) and grad_color = L1 part - SSIM part;
//   mapping_loss_reduce    one workgroup: the partials in a fixed order into loss_values[slot].
// The window weights are computed on the host exactly as src/losses/gaussian_window.cpp
// (double, normalised), then rounded to float. Arithmetic is float; sums are trees in a fixed
// order (deterministic, no atomics).
#include <array>
#include <cstdint>
#include <memory>

#include <hierslam/mapping_settings.h>

#include "raster/vulkan/batch.h"
#include "raster/vulkan/buffer.h"
#include "raster/vulkan/kernel.h"

namespace hierslam::vk {

class MappingLoss {
 public:
  explicit MappingLoss(std::shared_ptr<Context> ctx);

  /// Records into `batch` the mapping loss of a render against an observed view,
  ///   L = depth * mean over valid pixels |d - d_obs|
  ///     + color * ((1 - ssim) * mean over W*H*3 values |c - c_obs| + ssim * (1 - mean SSIM(c, c_obs)))
  /// and its gradient: writes dL/dc into grad_color (W*H*3 floats, interleaved rgb as ImageF) and
  /// dL/dd into grad_depth (W*H floats), ensuring their sizes, and writes L (float) into
  /// loss_values[slot] (ensure loss_values holds slot+1 floats before calling; the class must
  /// not resize it, other slots keep their values). Valid depth pixel: d_obs > 0 and finite
  /// (observed depth may hold NaN / inf / 0); `valid_depth_pixels` is their count (the host
  /// computes it once per view); 0 valid pixels => the depth term and its gradient are 0.
  /// color, depth: the render (float buffers W*H*3 and W*H); observed_color/observed_depth: the
  /// view, same layouts. Nothing is submitted: the caller submits the batch.
  ///
  /// SSIM is skipped (as on the CPU) when weights.ssim <= 0, and also when weights.color == 0
  /// (its contribution is then 0). The object's scratch buffers (coefficients, partial sums)
  /// are reused by the next record(): several calls may go into one batch (the batch's
  /// barriers order them). The gradient buffers must not be any of the four inputs. Throws hierslam::Error for a negative size, an image too large for
  /// 32-bit indices, an input buffer smaller than its image or loss_values without slot + 1
  /// floats.
  void record(Batch& batch, const Buffer& color, const Buffer& depth,
              const Buffer& observed_color, const Buffer& observed_depth, int width, int height,
              uint32_t valid_depth_pixels, const MappingLossWeights& weights,
              Buffer& grad_color, Buffer& grad_depth, Buffer& loss_values, uint32_t slot);

  /// The SSIM window as the shaders get it (float of gaussian_window.cpp's doubles).
  const std::array<float, 11>& window() const { return window_; }

 private:
  std::shared_ptr<Context> ctx_;
  Kernel forward_, backward_, reduce_;
  Buffer coef_;      // 9 W H floats: a, b, c per channel, planar
  Buffer partials_;  // 3 floats per 16 x 16 tile
  std::array<float, 11> window_{};
};

}  // namespace hierslam::vk
