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
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <hierslam/camera.h>
#include <hierslam/gaussian_map.h>
#include <hierslam/image.h>

namespace hierslam {

struct RasterSettings {
  /// Render the D semantic channels (tracking needs none of them).
  bool render_semantics = true;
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
  ImageF final_T;       ///< W x H x 1, transmittance after the last contributor
  ImageI32 last_index;  ///< W x H x 1, entries of the pixel's tile list visited (0 = none)
  RasterStats stats;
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

/// The mapping loss of one view (README "Mapping"), with D the rendered depth, C the colour:
///   depth * mean over valid-depth pixels |D - D_obs|
///   + color * ((1 - ssim) * mean |C - C_obs| + ssim * (1 - mean SSIM(C, C_obs)))
/// (valid depth: D_obs > 0 and finite; SSIM as losses.h's mean_ssim).
struct MapLossWeights {
  double depth = 1.0, color = 0.5, ssim = 0.2;
};

/// Adam over the five parameter groups, each with its own step size (optim::Adam's update).
struct MapAdamSettings {
  double lr_means = 1e-4, lr_log_radii = 1e-3, lr_colors = 2.5e-3, lr_opacity = 0.05,
         lr_semantics = 0.05;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-15;
};

/// The semantic term of a mapping iteration: given the rendered semantic channels (W x H x D)
/// it returns its loss and writes dL/d(semantics) (W x H x D) into `grad`.
using SemanticLossFn = std::function<double(const ImageF& semantics, ImageF* grad)>;

/// What an optimizer needs of a class tree to compute the hierarchical semantic loss itself
/// (semantics.h's semantic_loss; slam fills it from the ClassTree).
struct SemanticLossTables {
  int dims = 0;                       ///< D
  int classes = 0;                    ///< K
  std::vector<int32_t> level_offset;  ///< per level: the first channel of its block
  std::vector<int32_t> level_size;    ///< per level: the channels of its block
  std::vector<int32_t> class_code;    ///< K x levels: class k's target within each block
};

/// One iteration's semantic term for an optimizer that computes it: L = inter * mean L_inter
/// + cross * mean L_cross over the view's counted pixels (semantics.h).
struct SemanticTerm {
  double inter = 0, cross = 0;
  /// F's parameters, K x D weights (row k = class k) then K biases; read when cross != 0.
  const float* head = nullptr;
};

/// What the semantic term gave.
struct SemanticTermResult {
  double inter = 0, cross = 0;   ///< the unweighted means (SemanticLossValue's)
  size_t pixels = 0;             ///< the view's counted pixels
  std::vector<float> head_grad;  ///< dL/dW (K x D) then dL/db (K), when cross != 0
};

/// Map optimisation over a set of views with fixed cameras: the loop of a mapping step.
/// Implementations keep what they can where the backend computes (the Vulkan one keeps the
/// views, the parameters, their gradients and Adam's moments on the device between
/// iterations, and sends nothing bigger than a few counters each iteration, unless a semantic
/// loss is given: its image and gradient cross over). Iterations and prunes act on the
/// optimizer's own copy of the map; finish() writes it back.
class MapOptimizer {
 public:
  virtual ~MapOptimizer() = default;
  /// Adds a view the iterations may use (colour W x H x 3, depth W x H x 1 in metres, 0 or
  /// NaN where there is none, taken with `camera`); returns its index. The images must stay
  /// alive until finish() (the host optimizer reads them in place; a device one copies them).
  virtual int add_view(const ImageF& color, const ImageF& depth, const Camera& camera) = 0;
  /// One iteration on view `view`: render, loss and its gradient, backward, one Adam step of
  /// every group (the semantic group only when the settings render semantics). With
  /// `semantic_loss`, the semantic channels go through it and its loss and gradient are added.
  /// Returns the iteration's loss (MapLossWeights' terms + the semantic loss).
  virtual double iterate(int view, const SemanticLossFn& semantic_loss = {}) = 0;
  /// Removes the Gaussians with opacity logit < max_opacity_logit, log radius >
  /// max_log_radius, or a mean (any coordinate) or log radius that is not finite, with their Adam moments,
  /// keeping the order of the others. Returns how many it removed; `removed` (may be null)
  /// gets a flag per Gaussian before the prune, 1 where it was removed.
  virtual size_t prune(float max_opacity_logit, float max_log_radius,
                       std::vector<unsigned char>* removed = nullptr) = 0;
  /// Gaussians in the optimizer's copy of the map.
  virtual size_t size() const = 0;

  /// Whether this optimizer computes the semantic loss itself (set_semantic_loss,
  /// set_view_targets, iterate_with_semantics; the Vulkan one does, on the device). The
  /// others throw from those three: give iterate() a SemanticLossFn instead.
  virtual bool computes_semantic_loss() const { return false; }
  /// The tree of the semantic loss (dims must be the map's).
  virtual void set_semantic_loss(const SemanticLossTables& tables);
  /// View `view`'s per-pixel class indices (W x H x 1, -1 = not counted; semantics.h's
  /// semantic_targets) and how many are counted.
  virtual void set_view_targets(int view, const ImageI32& targets, size_t counted);
  /// iterate() with the semantic term computed by the optimizer on the view's targets; its
  /// loss (inter * mean L_inter + cross * mean L_cross) is part of the result, `result`
  /// (may be null) gets the means and F's gradient.
  virtual double iterate_with_semantics(int view, const SemanticTerm& term, SemanticTermResult* result);
  /// Writes the optimised map into `map` (resized to size()).
  virtual void finish(GaussianMap& map) = 0;
};

/// The tracking loss of one frame (tracking.h's tracking_loss): over the pixels with observed
/// depth > 0 whose rendered silhouette exceeds silhouette_threshold (the mask is held fixed
/// for the gradient), the sum of depth |D - D_obs| + color sum_c |C - C_obs|.
struct PoseLossWeights {
  double depth = 1.0, color = 0.5, silhouette_threshold = 0.99;
};

/// The tracking loss at one pose.
struct PoseLoss {
  double value = 0;
  size_t masked_pixels = 0;  ///< pixels counted
  size_t valid_pixels = 0;   ///< pixels with observed depth > 0
  /// dL/dxi of the left update T_cw <- exp(xi^) T_cw (translation first), when asked for.
  Vec6 gradient = Vec6::Zero();
};

/// The tracking loss of one frame against a fixed map as a function of the camera pose: what
/// a first-order tracker evaluates each iteration. The Vulkan one keeps the frame, the render
/// and the gradients on the device and reads back the loss, two counts and the 6 gradient
/// values.
class PoseObjective {
 public:
  virtual ~PoseObjective() = default;
  /// The loss at `world_to_camera` and, with `gradient`, its gradient.
  virtual PoseLoss evaluate(const Mat4& world_to_camera, bool gradient) = 0;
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
  /// A PoseObjective of `map` against the frame (colour W x H x 3, depth W x H x 1, taken
  /// with `intrinsics`) that runs on this backend's device, or nullptr when the backend has
  /// none (slam's host objective serves it). Until it is destroyed it owns the backend's
  /// resident map: use this rasterizer for nothing else in between. The images must stay alive
  /// while it is.
  virtual std::unique_ptr<PoseObjective> device_pose_objective(const GaussianMap& map,
                                                               const ImageF& color,
                                                               const ImageF& depth,
                                                               const Intrinsics& intrinsics,
                                                               const PoseLossWeights& weights) {
    (void)map, (void)color, (void)depth, (void)intrinsics, (void)weights;
    return nullptr;
  }
  /// A MapOptimizer for `map` that runs on this backend's device, or nullptr when the backend
  /// has none (the CPU backend's data is on the host already; slam's host loop serves it).
  /// Until its finish(), the optimizer owns the backend's resident map: use this rasterizer
  /// for nothing else in between.
  virtual std::unique_ptr<MapOptimizer> device_map_optimizer(const GaussianMap& map,
                                                             const RasterSettings& settings,
                                                             const MapLossWeights& loss,
                                                             const MapAdamSettings& adam) {
    (void)map, (void)settings, (void)loss, (void)adam;
    return nullptr;
  }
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
