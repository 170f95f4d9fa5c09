#pragma once
// The rasterizer interface: one forward pass writes every output channel, one backward pass
// gives the gradients of a loss with respect to every map parameter and the camera pose.
//
// Conventions (see README "Rasterizer"): EWA projection of isotropic Gaussians with 0.3 px^2
// added to the 2D covariance (the Jacobian taken at the mean clamped to 1.3 x the view),
// 16x16 tiles, a Gaussian contributes to a pixel only inside its
// 3-sigma ellipse (power <= 4.5), alpha = min(0.99, opacity * exp(-power)), contributions with
// alpha < 1/255 are skipped, blending stops before the transmittance T would drop below 1e-4,
// Gaussians whose camera-space z is below `near_plane` are culled. Background is zero.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <hierslam/camera.h>
#include <hierslam/gaussian_map.h>
#include <hierslam/image.h>

namespace hierslam {

/// A random subset of the pixels for the semantic channels (mapping.semantic_pixels): about
/// `pixels` of the view's pixels, each drawn on its own from a hash of (seed, iteration, pixel
/// index), a fresh set for each iteration. 0 (or a count covering the view) is every pixel.
struct SemanticPixelSample {
  int pixels = 0;
  uint64_t seed = 0;
  int iteration = 0;
};

struct RasterSettings {
  /// Render the D semantic channels (tracking needs none of them).
  bool render_semantics = true;
  /// Blend the semantic channels only at these pixels: elsewhere forward() leaves them 0 and
  /// backward() reads no semantic gradient there (a loss on the set alone loses nothing). The
  /// colour, depth and silhouette are rendered everywhere. Every backend draws the same set.
  SemanticPixelSample semantic_pixels;
  /// Gaussians closer than this (camera-space z, metres) are culled.
  float near_plane = 0.05f;
  /// OpenMP threads; 0 uses the OpenMP default.
  int threads = 0;
  /// Sum the backward pass's gradients in a fixed order, so that two runs give bit-identical
  /// gradients. The CPU backend always does; the Vulkan backend otherwise sums with atomics
  /// (faster on GPUs). The environment variable HIERSLAM_VULKAN_DETERMINISTIC=1 also sets it.
  bool deterministic = false;
};

/// Counts of one forward pass.
struct RasterStats {
  size_t gaussians = 0;      ///< Gaussians in the map
  size_t visible = 0;        ///< Gaussians that survived culling
  size_t intersections = 0;  ///< (tile, Gaussian) keys sorted
  size_t pairs = 0;          ///< Gaussian-pixel pairs blended (passed every threshold)
  // Wall time of the stages, milliseconds.
  double project_ms = 0;     ///< project + cull
  double sort_ms = 0;        ///< scan, key emission, radix sort, tile ranges
  double blend_ms = 0;       ///< forward blend
};

/// Backend-private data the backward pass needs (projected Gaussians, sorted lists).
class RasterState;

struct RenderResult {
  ImageF color;         ///< W x H x 3
  ImageF depth;         ///< W x H x 1, blended camera-space z (not normalised by silhouette)
  ImageF silhouette;    ///< W x H x 1, sum of alpha * T
  ImageF semantics;     ///< W x H x D, empty unless D > 0 and render_semantics
  RasterStats stats;
  /// What backward() and pose_jacobian() walk back from: the projection, the sorted lists and
  /// the blend's per-pixel record (backend-private).
  std::shared_ptr<const RasterState> state;
};

/// dL/d(output) for each channel; an empty image means a zero gradient.
struct RenderGradInput {
  ImageF color, depth, silhouette, semantics;
};

/// dL/d(parameter), laid out as the map's buffers, plus dL/dxi of the pose at xi = 0 for the
/// left update T_cw <- exp(xi^) T_cw. `semantics` is empty when the forward pass rendered no
/// semantic channels (their gradient is then zero).
struct MapGradients {
  std::vector<float> means, log_radii, colors, opacity_logits, semantics;
  Vec6 pose = Vec6::Zero();
  // Wall time of the backward stages, milliseconds.
  double blend_ms = 0;    ///< backward blend
  double project_ms = 0;  ///< per-Gaussian reduction and projection backward
};

/// Per-pixel derivatives of the rendered colour, depth and silhouette with respect to the pose
/// twist xi (translation first) of the left update T_cw <- exp(xi^) T_cw at xi = 0, from one
/// forward-mode pass of the blend after a forward pass: the analytic per-pixel Jacobians of the
/// second-order tracker. Sum over pixels of g . J equals the backward pass's `pose` gradient
/// for output gradients g.
struct PoseJacobian {
  static constexpr int kChannels = 5;  ///< r, g, b, depth, silhouette
  static constexpr int kWidth = 30;    ///< kChannels x 6 twist components
  /// W x H x 30, channel-major per pixel: value [6 * c + k] is d(channel c)/dxi_k. Pixels the
  /// stride skips are 0.
  ImageF image;
  int stride = 1;  ///< the pixels computed are those with x % stride == 0 and y % stride == 0
  double ms = 0;   ///< wall time of the pass, milliseconds
  /// The 30 derivatives of pixel (x, y).
  const float* at(int x, int y) const { return &image.at(x, y, 0); }
};

class Rasterizer {
 public:
  virtual ~Rasterizer() = default;
  virtual std::string name() const = 0;
  virtual RenderResult forward(const GaussianMap& map, const Camera& camera,
                               const RasterSettings& settings) = 0;
  /// `forward` must be the result of forward() on the same map, camera and settings.
  virtual MapGradients backward(const GaussianMap& map, const Camera& camera,
                                const RasterSettings& settings, const RenderResult& forward,
                                const RenderGradInput& grad) = 0;
  /// The per-pixel pose Jacobian of the render `forward` (the result of forward() on the same
  /// map, camera and settings), computed on the pixels of a `stride` grid (1 = every pixel).
  virtual PoseJacobian pose_jacobian(const GaussianMap& map, const Camera& camera,
                                     const RasterSettings& settings, const RenderResult& forward,
                                     int stride = 1) = 0;
  /// Bytes this backend has moved between host and device memory so far (0 for the CPU
  /// backend): what a discrete GPU sends over the bus, for benchmarks and tests.
  virtual uint64_t transferred_bytes() const { return 0; }
};

/// The OpenMP CPU backend, the reference every other backend is tested against.
std::unique_ptr<Rasterizer> make_cpu_rasterizer();

/// The CPU backend's float blends are compiled for several instruction sets ("avx512",
/// "avx2", "sse2" on x86-64) and run the best one the processor has, or the one the
/// environment variable HIERSLAM_SIMD names. For benchmarks: the variants this processor runs
/// (best first), the one in use, and a process-wide switch (throws hierslam::Error naming the
/// choices for one it does not run). Every variant computes the same images within float
/// rounding (tests/raster/test_forward.cpp).
std::vector<std::string> cpu_simd_variants();
std::string cpu_simd_variant();
void set_cpu_simd_variant(const std::string& name);

/// The Vulkan compute backend (docs/vulkan.md). `device_selector`: "" = the first discrete GPU,
/// else the first device (the environment variable HIERSLAM_VULKAN_DEVICE replaces ""); a
/// decimal index into the device list; or a case-insensitive substring of the device name.
/// Throws hierslam::Error when the build has no Vulkan backend, there is no Vulkan loader or
/// device, or no device matches (the message lists the devices found).
std::unique_ptr<Rasterizer> make_vulkan_rasterizer(const std::string& device_selector = "");

/// The backend "auto" stands for: "vulkan" when a Vulkan device can be opened, else "cpu"
/// (with `note`, when given, saying why); other names come back unchanged. Opens a device but
/// builds no pipelines (cheaper than make_rasterizer when only the name is wanted).
std::string resolve_backend(const std::string& backend, std::string* note = nullptr);

/// A backend by name: "cpu", "vulkan" (or "vulkan:<device selector>") or "auto" (Vulkan when a
/// device is usable, else the CPU backend). When `note` is given it receives why "auto" fell
/// back to the CPU (empty otherwise). Throws hierslam::Error for an unknown name or when the
/// asked-for backend cannot start.
std::unique_ptr<Rasterizer> make_rasterizer(const std::string& backend, std::string* note = nullptr);

}  // namespace hierslam
