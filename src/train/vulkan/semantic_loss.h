#pragma once
// The hierarchical semantic loss and its gradients on the device, so that a semantic mapping
// iteration can stay on the Vulkan device: the twin of semantics_detail::semantic_loss_impl
// (src/semantics/semantic_loss_kernel.h, the reference; float per-pixel maths), for targets
// already mapped to class indices. Kernels (shaders/semantic_loss*.comp, the register bodies in
// semantic_loss.glsl), recorded into the caller's batch:
//   semantic_loss_inter        per pixel: L_inter (softmax CE per level block) and its dL/dh
//                              (every channel written, 0 at pixels not counted), per-workgroup
//                              loss sums;
//   with the cross term (cross != 0):
//   semantic_loss_prepare      F's weights as vec4 rows (zero tail) for the dot products;
//   semantic_loss_cross_d<n>   per pixel (D <= n, n = 16, 32, .., 128: the embedding and dL/dh
//                              in registers, the classes looped in the same order by every
//                              invocation): the K logits z = W h + b once, online M = max z,
//                              S = sum exp(z - M) (kept per pixel for the next kernel) and
//                              sum exp(z - M) W_j, L_cross, and dL/dh += W^T G added to grad;
//   semantic_loss_head_d<n>    per class (W_j and its gradient in registers): dL/dW = G H^T,
//                              dL/db = G summed over a chunk of pixels into a slot (G recomputed
//                              from z and the pixel's M, S; never stored);
//   semantic_loss_cross_wide,  the same for D > 128 (up to 2048), sub-blocks of pixels staged
//   semantic_loss_head_wide    in shared memory;
//   semantic_loss_head_reduce  the slots added in order into head_grad;
//   semantic_loss_values       the loss sums in a fixed order into values[slot], [slot + 1].
// Arithmetic is float; every sum has a fixed order (deterministic, no atomics). No assumption
// on the subgroup size; at most 256 invocations per workgroup, < 16 KiB of shared memory, push
// constants < 128 bytes. On devices of type "cpu" (lavapipe, whose shader loops stop silently
// after 65535 iterations per invocation) the host checks every kernel's loop count and throws
// hierslam::Error naming the sizes where one cannot fit; the chunks of the head gradient are
// sized to stay far below it on every device.
#include <cstdint>
#include <memory>
#include <vector>

#include "raster/vulkan/batch.h"
#include "raster/vulkan/buffer.h"
#include "raster/semantic_pixels.h"
#include "raster/vulkan/kernel.h"
#include "train/semantic_term.h"

namespace hierslam::vk {

/// What the device needs of a class tree (train::SemanticLossTables::of(tree)).
using SemanticLossTables = train::SemanticLossTables;

class SemanticLoss {
 public:
  /// The widest embedding of the register kernels (semantic_loss_{cross,head}_d<n>); wider
  /// ones take the (much slower) wide kernels.
  static constexpr int kMaxRegisterDims = 128;
  /// Throws hierslam::Error for inconsistent tables (a block past D, a code past its block, ...)
  /// and for D > 2048 (the shared-memory staging of one pixel's embedding).
  SemanticLoss(std::shared_ptr<Context> ctx, const SemanticLossTables& tables);

  /// Records into `batch` (nothing submitted) the loss of the rendered embeddings `semantics`
  /// (W*H*D floats, pixel-major as ImageF) against `targets` (W*H int32: the class index
  /// 0..K-1 of each pixel, -1 = not counted; the host maps labels to indices; values >= K are
  /// not counted either), `counted` = the number of pixels with a target >= 0 (the host knows
  /// it), with the weights as SemanticLossWeights (inter, cross: L = inter * mean L_inter +
  /// cross * mean L_cross over the counted pixels). `head`: F's parameters, K*D weights (row
  /// j = class j, as LinearHead::weights()) then K biases, floats; read only when cross != 0.
  /// Writes:
  ///   grad_semantics: dL/dh, W*H*D floats (0 at pixels not counted) (ensure its size);
  ///   values[slot] = mean L_inter, values[slot + 1] = mean L_cross (0 when cross == 0)
  ///     (unweighted means, as SemanticLossValue::inter/cross; the caller ensures values
  ///     holds slot + 2 floats; other slots untouched);
  ///   head_grad (only when cross != 0; ensure its size): dL/dW (K*D) then dL/db (K), floats,
  ///     as LinearHead::Gradient with the same weighting.
  /// counted == 0: everything zero.
  /// The object's scratch buffers are reused by the next record(): several calls may go into
  /// one batch (its barriers order them). The outputs must not alias the inputs. Throws
  /// hierslam::Error for a negative size, counted > W*H, an input or `values` smaller than
  /// needed, an image too large for 32-bit indices, or (devices of type "cpu") sizes whose
  /// loops cannot fit lavapipe's limit.
  void record(Batch& batch, const Buffer& semantics, const Buffer& targets, uint32_t counted,
              int width, int height, float inter, float cross, const Buffer& head,
              Buffer& grad_semantics, Buffer& head_grad, Buffer& values, uint32_t slot);

  /// Records into `batch` the targets of a semantic pixel set: `sampled` (ensured, W*H int32)
  /// = `targets` at the set's pixels, -1 elsewhere (shaders/semantic_pixel_targets.comp).
  void record_sampled_targets(Batch& batch, const Buffer& targets, uint32_t pixels,
                              const raster::SemanticPixelSet& set, Buffer& sampled);

  const SemanticLossTables& tables() const { return tables_; }

  /// How record() cuts the work for an image of `pixels` pixels (informative; the tests print
  /// it): the kernels, chunks and slots of the head gradient, the scratch bytes and the largest
  /// loop count of any invocation.
  struct Plan {
    uint32_t dims4 = 0;          ///< ceil(D / 4)
    uint32_t vec4s = 0;          ///< C: vec4 registers per embedding (D <= 4 C), 0: the wide kernels
    uint32_t pb = 0;             ///< wide kernels: pixels per sub-block
    uint32_t nsub = 0;           ///< wide kernels: sub-blocks per chunk
    uint32_t cb2 = 0;            ///< classes per head workgroup
    uint32_t class_blocks = 0;   ///< ceil(K / cb2)
    uint32_t chunk_pixels = 0;   ///< pixels per chunk of the head gradient
    uint32_t chunks = 0;         ///< chunks of chunk_pixels pixels
    uint32_t slots = 0;          ///< partial sums of F's gradient kept at once
    uint32_t head_dispatches = 0;///< ceil(chunks / slots)
    uint32_t inter_groups = 0;   ///< workgroups of semantic_loss_inter
    uint32_t cross_groups = 0;   ///< workgroups of semantic_loss_cross_* (0 without the term)
    uint64_t scratch_bytes = 0;  ///< the object's buffers at this size (tables included)
    uint64_t max_loops = 0;      ///< estimated loop iterations of the busiest invocation
    const char* busiest = "";    ///< the kernel of max_loops
  };
  Plan plan(uint64_t pixels, bool cross) const;

  /// Testing: keep at most `n` slots of F's gradient's partial sums (0 = the default sizing),
  /// so that the chunks take several accumulating dispatches.
  void set_max_slots(uint32_t n) { max_slots_ = n; }
  /// Testing: `n` pixels per chunk of F's gradient (0 = the default sizing; the wide kernels
  /// round it up to whole sub-blocks). Record() still refuses, on devices of type "cpu", a
  /// chunk whose loop would pass lavapipe's limit.
  void set_chunk_pixels(uint32_t n) { chunk_pixels_ = n; }

 private:
  void check_loops(const char* kernel, uint64_t loops, uint64_t pixels) const;
  void record_cross(Batch& batch, const Plan& pl, const Buffer& semantics, const Buffer& targets,
                    const Buffer& head, Buffer& grad_semantics, Buffer& head_grad, uint64_t P, float cross_scale);

  std::shared_ptr<Context> ctx_;
  SemanticLossTables tables_;
  uint64_t inter_loops_ = 0;  // loop iterations of one semantic_loss_inter invocation
  uint32_t max_slots_ = 0;    // set_max_slots
  uint32_t chunk_pixels_ = 0; // set_chunk_pixels
  uint32_t vec4s_ = 0;        // C of the register kernels, 0 = the wide kernels
  Kernel prepare_, inter_, head_reduce_, values_, pixel_targets_;
  std::unique_ptr<Kernel> cross_, head_;  // semantic_loss_{cross,head}_d<4C> or _wide
  Buffer tables_buf_;      // offset[L], size[L], code[K L] (int32)
  Buffer w4_;              // K x (C or D4) vec4
  Buffer stats_;           // per pixel (M, w_cross / (N S))
  Buffer loss_partials_;   // inter groups + cross groups floats
  Buffer head_partials_;   // slots x (K D4 4 + K) floats
};

}  // namespace hierslam::vk
