#pragma once
// Every kernel's push constants, as the host writes them: one struct per shader push block,
// member for member, with GLM types where the shader has vectors and matrices (GLM mirrors
// GLSL's types; Eigen stays the engine's maths). Push blocks use the std430 rules: scalars at
// 4-byte alignment, vec2 at 8, vec4 and mat4 columns at 16, a struct at its largest member's.
// GLM's types have no alignment of their own, so padding is written out and the offsets are
// checked below with static_assert.
//
// Each struct lists its members in members(); Kernel reads the shader's push block (offset and
// size of each member) from the SPIR-V and Batch::dispatch compares the two the first time a
// struct is pushed to a kernel, so a struct that drifts from its shader fails with a message
// naming both, instead of the kernel reading shifted values.
#include <cstddef>
#include <cstdint>
#include <string>
#include <tuple>
#include <typeinfo>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec4.hpp>

namespace hierslam::vk {

/// One member of a push block: where it starts and how many bytes it holds.
struct PushMember {
  uint32_t offset = 0, size = 0;
  bool operator==(const PushMember& o) const { return offset == o.offset && size == o.size; }
};

/// A push struct's layout, from its members() (see push_layout()).
struct PushLayout {
  std::string name;
  uint32_t size = 0;
  std::vector<PushMember> members;
};

/// The camera, as shaders/camera.glsl's HsCamera: p_c = world_to_camera * (p_w, 1).
struct CameraBlock {
  glm::mat4 world_to_camera{1.f};  ///< column-major, [column][row], as GLSL
  glm::vec4 intrinsics{0.f};       ///< fx, fy, cx, cy
  glm::uvec2 size{0u};             ///< width, height
  float near_plane = 0.f;
  float unused = 0.f;              ///< std430 rounds the struct up to 16 bytes
};
static_assert(offsetof(CameraBlock, intrinsics) == 64 && offsetof(CameraBlock, size) == 80 &&
                  offsetof(CameraBlock, near_plane) == 88 && sizeof(CameraBlock) == 96,
              "CameraBlock is laid out as std430 lays out HsCamera");

// ---- forward stages (forward_pass.cpp) ----

/// shaders/project_gaussians.comp
struct ProjectPush {
  CameraBlock camera;
  uint32_t count = 0;  ///< N
  static auto members() { return std::make_tuple(&ProjectPush::camera, &ProjectPush::count); }
};
/// shaders/emit_keys.comp
struct EmitKeysPush {
  uint32_t count, tiles_x;
  static auto members() { return std::make_tuple(&EmitKeysPush::count, &EmitKeysPush::tiles_x); }
};
/// shaders/tile_ranges.comp
struct TileRangesPush {
  uint32_t count;  ///< K keys
  static auto members() { return std::make_tuple(&TileRangesPush::count); }
};
/// shaders/blend_forward.comp
struct BlendForwardPush {
  uint32_t width, height, tiles_x;
  uint32_t render_dims;    ///< D channels rendered (0: none)
  uint32_t semantic_dims;  ///< D of the map (stride of `semantics`)
  uint32_t window_begin, window_end;  ///< key positions in the tile list blended by this dispatch
  uint32_t first_window, last_window;
  uint32_t semantic_key, semantic_threshold;  ///< the semantic pixel set (semantic_pixels.h)
  static auto members() {
    using P = BlendForwardPush;
    return std::make_tuple(&P::width, &P::height, &P::tiles_x, &P::render_dims, &P::semantic_dims,
                           &P::window_begin, &P::window_end, &P::first_window, &P::last_window,
                           &P::semantic_key, &P::semantic_threshold);
  }
};

// ---- sort and scan (radix_sort.cpp, scan.cpp) ----

/// shaders/radix_sort_histogram.comp and radix_sort_scatter.comp
struct RadixSortPush {
  uint32_t count, blocks, word, shift;
  static auto members() {
    return std::make_tuple(&RadixSortPush::count, &RadixSortPush::blocks, &RadixSortPush::word,
                           &RadixSortPush::shift);
  }
};
/// shaders/scan_blocks.comp
struct ScanBlocksPush {
  uint32_t n_in, n_out;
  static auto members() { return std::make_tuple(&ScanBlocksPush::n_in, &ScanBlocksPush::n_out); }
};
/// shaders/scan_add.comp
struct ScanAddPush {
  uint32_t n;
  static auto members() { return std::make_tuple(&ScanAddPush::n); }
};

// ---- adjoints and the pose Jacobian (backward_pass.cpp) ----

/// shaders/blend_backward.comp (all three variants)
struct BlendBackwardPush {
  uint32_t width, height, tiles_x;
  uint32_t semantic_dims;  ///< D of the map: records are 10 + D wide
  uint32_t grad_dims;      ///< semantic channels with a gradient
  uint32_t has_color, has_depth, has_silhouette;
  uint32_t pass, pass_keys, last_pass;
  uint32_t semantic_key, semantic_threshold;  ///< the semantic pixel set (semantic_pixels.h)
  static auto members() {
    using P = BlendBackwardPush;
    return std::make_tuple(&P::width, &P::height, &P::tiles_x, &P::semantic_dims, &P::grad_dims,
                           &P::has_color, &P::has_depth, &P::has_silhouette, &P::pass, &P::pass_keys,
                           &P::last_pass, &P::semantic_key, &P::semantic_threshold);
  }
};
/// shaders/project_backward.comp
struct ProjectBackwardPush {
  CameraBlock camera;  ///< the rotation and, with the image size, the EWA guard band
  uint32_t count = 0, semantic_dims = 0;
  uint32_t use_records = 0;  ///< 1: sums are per key slot records, 0: per Gaussian accumulators
  static auto members() {
    using P = ProjectBackwardPush;
    return std::make_tuple(&P::camera, &P::count, &P::semantic_dims, &P::use_records);
  }
};
/// shaders/pose_reduce.comp
struct PoseReducePush {
  uint32_t partials;  ///< 6-vectors in pose_partials
  static auto members() { return std::make_tuple(&PoseReducePush::partials); }
};
/// shaders/pose_tangents.comp
struct PoseTangentsPush {
  CameraBlock camera;
  uint32_t count = 0;
  static auto members() { return std::make_tuple(&PoseTangentsPush::camera, &PoseTangentsPush::count); }
};
/// shaders/pose_jacobian.comp
struct PoseJacobianPush {
  uint32_t width, height, tiles_x, stride;
  static auto members() {
    using P = PoseJacobianPush;
    return std::make_tuple(&P::width, &P::height, &P::tiles_x, &P::stride);
  }
};

// ---- the device loops: Adam, pruning, the losses ----

/// shaders/adam.comp
struct AdamPush {
  uint32_t count;
  float b1, b2, eps;
  float step;         ///< lr / (1 - b1^t)
  float inv_sqrt_c2;  ///< 1 / sqrt(1 - b2^t)
  static auto members() {
    return std::make_tuple(&AdamPush::count, &AdamPush::b1, &AdamPush::b2, &AdamPush::eps, &AdamPush::step,
                           &AdamPush::inv_sqrt_c2);
  }
};
/// shaders/prune_flags.comp
struct PruneFlagsPush {
  uint32_t count;
  float max_opacity_logit, max_log_radius;
  static auto members() {
    return std::make_tuple(&PruneFlagsPush::count, &PruneFlagsPush::max_opacity_logit,
                           &PruneFlagsPush::max_log_radius);
  }
};
/// shaders/compact.comp
struct CompactPush {
  uint32_t values;  ///< count * stride
  uint32_t stride;
  static auto members() { return std::make_tuple(&CompactPush::values, &CompactPush::stride); }
};
/// shaders/tracking_loss.comp
struct TrackingLossPush {
  uint32_t pixels;
  float depth_weight, color_weight, threshold;
  static auto members() {
    using P = TrackingLossPush;
    return std::make_tuple(&P::pixels, &P::depth_weight, &P::color_weight, &P::threshold);
  }
};
/// Taps of the SSIM window (shaders/mapping_loss.glsl HS_ML_TAPS).
constexpr int kSsimTaps = 11;
/// shaders/mapping_loss_forward.comp
struct MappingLossForwardPush {
  uint32_t width, height;
  uint32_t ssim;       ///< 1: compute SSIM (coefficients and its partial sums)
  float depth_grad;    ///< w_depth / valid depth pixels (0 when none)
  float color_grad;    ///< w_color (1 - s) / (3 W H): the L1 gradient without SSIM
  float window[kSsimTaps];
  static auto members() {
    using P = MappingLossForwardPush;
    return std::make_tuple(&P::width, &P::height, &P::ssim, &P::depth_grad, &P::color_grad, &P::window);
  }
};
/// shaders/mapping_loss_backward.comp
struct MappingLossBackwardPush {
  uint32_t width, height;
  float l1_grad;    ///< w_color (1 - s) / (3 W H)
  float ssim_grad;  ///< w_color s / (3 W H)
  float window[kSsimTaps];
  static auto members() {
    using P = MappingLossBackwardPush;
    return std::make_tuple(&P::width, &P::height, &P::l1_grad, &P::ssim_grad, &P::window);
  }
};
/// shaders/mapping_loss_reduce.comp: loss_values[slot] = depth_mean * column 0 + color_mean *
/// column 1 + ssim_weight * ssim_mean * column 2 of the partials (one weight 1, the others 0:
/// the plain sum of one column).
struct LossReducePush {
  uint32_t groups, slot;
  float depth_mean, color_mean, ssim_weight, ssim_mean;
  static auto members() {
    using P = LossReducePush;
    return std::make_tuple(&P::groups, &P::slot, &P::depth_mean, &P::color_mean, &P::ssim_weight,
                           &P::ssim_mean);
  }
};

// ---- the semantic loss (semantic_loss.cpp) ----

/// shaders/semantic_loss_prepare.comp
struct SemanticPreparePush {
  uint32_t dims, dims4, classes, stride4;
  static auto members() {
    using P = SemanticPreparePush;
    return std::make_tuple(&P::dims, &P::dims4, &P::classes, &P::stride4);
  }
};
/// shaders/semantic_loss_inter.comp
struct SemanticInterPush {
  uint32_t pixels, dims, levels, classes, groups;
  float scale;  ///< w_inter / N
  static auto members() {
    using P = SemanticInterPush;
    return std::make_tuple(&P::pixels, &P::dims, &P::levels, &P::classes, &P::groups, &P::scale);
  }
};
/// shaders/semantic_loss_cross_registers.comp (every width)
struct SemanticCrossPush {
  uint32_t pixels, dims, dims4, classes, groups, partial_base;
  float scale;  ///< w_cross / N
  static auto members() {
    using P = SemanticCrossPush;
    return std::make_tuple(&P::pixels, &P::dims, &P::dims4, &P::classes, &P::groups, &P::partial_base,
                           &P::scale);
  }
};
/// shaders/semantic_loss_cross_wide.comp
struct SemanticCrossWidePush {
  uint32_t pixels, dims, dims4, classes, pb, groups, partial_base;
  float scale;
  static auto members() {
    using P = SemanticCrossWidePush;
    return std::make_tuple(&P::pixels, &P::dims, &P::dims4, &P::classes, &P::pb, &P::groups,
                           &P::partial_base, &P::scale);
  }
};
/// shaders/semantic_loss_head_registers.comp (every width)
struct SemanticHeadPush {
  uint32_t pixels, dims, dims4, classes, chunk_pixels, chunk_base, slots, accumulate;
  float scale;
  static auto members() {
    using P = SemanticHeadPush;
    return std::make_tuple(&P::pixels, &P::dims, &P::dims4, &P::classes, &P::chunk_pixels, &P::chunk_base,
                           &P::slots, &P::accumulate, &P::scale);
  }
};
/// shaders/semantic_loss_head_wide.comp
struct SemanticHeadWidePush {
  uint32_t pixels, dims, dims4, classes, pb, cb2, nsub, chunk_base, slots, accumulate;
  float scale;
  static auto members() {
    using P = SemanticHeadWidePush;
    return std::make_tuple(&P::pixels, &P::dims, &P::dims4, &P::classes, &P::pb, &P::cb2, &P::nsub,
                           &P::chunk_base, &P::slots, &P::accumulate, &P::scale);
  }
};
/// shaders/semantic_loss_head_reduce.comp
struct SemanticHeadReducePush {
  uint32_t dims, dims4, classes, slots;
  static auto members() {
    using P = SemanticHeadReducePush;
    return std::make_tuple(&P::dims, &P::dims4, &P::classes, &P::slots);
  }
};
/// shaders/semantic_pixel_targets.comp
struct SemanticPixelTargetsPush {
  uint32_t pixels, width, tiles_x;
  uint32_t semantic_key, semantic_threshold;  ///< the semantic pixel set (semantic_pixels.h)
  static auto members() {
    using P = SemanticPixelTargetsPush;
    return std::make_tuple(&P::pixels, &P::width, &P::tiles_x, &P::semantic_key, &P::semantic_threshold);
  }
};
/// shaders/semantic_loss_values.comp
struct SemanticValuesPush {
  uint32_t inter_groups, cross_base;
  uint32_t cross_groups;  ///< 0 without the cross term
  uint32_t slot;
  float count;            ///< N (0: both values 0)
  static auto members() {
    using P = SemanticValuesPush;
    return std::make_tuple(&P::inter_groups, &P::cross_base, &P::cross_groups, &P::slot, &P::count);
  }
};

namespace detail {

template <typename T, typename M>
PushMember member_of(M T::*member) {
  static const T probe{};
  const auto* base = reinterpret_cast<const unsigned char*>(&probe);
  const auto* at = reinterpret_cast<const unsigned char*>(&(probe.*member));
  return {uint32_t(at - base), uint32_t(sizeof(M))};
}

}  // namespace detail

std::string type_name(const char* mangled);

/// The layout of push struct T, built once from T::members().
template <typename T>
const PushLayout& push_layout() {
  static const PushLayout layout = [] {
    PushLayout l{type_name(typeid(T).name()), uint32_t(sizeof(T)), {}};
    std::apply([&](auto... m) { (l.members.push_back(detail::member_of(m)), ...); }, T::members());
    return l;
  }();
  return layout;
}

}  // namespace hierslam::vk
