// The mapping loss on the device (see mapping_loss.h and shaders/mapping_loss_*.comp).
#include "train/vulkan/mapping_loss.h"

#include <cmath>
#include <string>

#include <hierslam/error.h>

#include "raster/vulkan/push_constants.h"

namespace hierslam::vk {
namespace {

constexpr uint32_t kTile = 16;    // HS_ML_TILE
constexpr int kRadius = 5;        // HS_ML_RADIUS: 11 taps, as losses_detail::kSsimRadius
static_assert(2 * kRadius + 1 == kSsimTaps, "the push constants hold the SSIM window");
constexpr double kSigma = 1.5;    // losses_detail::kSsimSigma
constexpr uint32_t kReduceGroup = 256;
// mapping_loss_reduce's strided loop runs groups / 256 iterations per invocation: keep it far
// below quirks::kLavapipeLoopLimit (device_quirks.h; this is 2^20 tiles, 268 M pixels).
constexpr uint64_t kMaxTiles = uint64_t(kReduceGroup) * 4096;

void require_floats(const Buffer& b, uint64_t floats, const char* what) {
  if (b.size() < floats * sizeof(float))
    throw Error(std::string("MappingLoss: ") + what + " buffer '" + b.name() + "' holds " +
                std::to_string(b.size() / sizeof(float)) + " floats, needs " + std::to_string(floats));
}

}  // namespace

MappingLoss::MappingLoss(std::shared_ptr<Context> ctx)
    : ctx_(ctx), forward_(ctx, "mapping_loss_forward"), backward_(ctx, "mapping_loss_backward"),
      reduce_(ctx, "mapping_loss_reduce"), coef_(ctx, "mapping loss ssim coefficients"),
      partials_(ctx, "mapping loss partial sums") {
  // Exactly losses_detail::ssim_window() (src/losses/gaussian_window.cpp): raster/ may not use
  // losses/, so the few lines are repeated; the test compares the two.
  double g[2 * kRadius + 1], sum = 0;
  for (int k = -kRadius; k <= kRadius; ++k) {
    g[k + kRadius] = std::exp(-double(k * k) / (2 * kSigma * kSigma));
    sum += g[k + kRadius];
  }
  for (int i = 0; i < 2 * kRadius + 1; ++i) window_[i] = float(g[i] / sum);
}

void MappingLoss::record(Batch& batch, const Buffer& color, const Buffer& depth,
                         const Buffer& observed_color, const Buffer& observed_depth, int width,
                         int height, uint32_t valid_depth_pixels,
                         const MappingLossWeights& weights, Buffer& grad_color,
                         Buffer& grad_depth, Buffer& loss_values, uint32_t slot) {
  if (width < 0 || height < 0)
    throw Error("MappingLoss: negative image size " + std::to_string(width) + "x" + std::to_string(height));
  const uint64_t n = uint64_t(width) * uint64_t(height);
  const uint64_t gx = (uint64_t(width) + kTile - 1) / kTile, gy = (uint64_t(height) + kTile - 1) / kTile;
  // The shaders index the 9 coefficient planes with 32-bit integers.
  if (9 * n > 0xffffffffull || gx * gy > kMaxTiles || gy > 65535 ||
      gx > ctx_->info().max_workgroup_count_x)
    throw Error("MappingLoss: image " + std::to_string(width) + "x" + std::to_string(height) +
                " is too large");
  require_floats(color, 3 * n, "rendered colour");
  require_floats(depth, n, "rendered depth");
  require_floats(observed_color, 3 * n, "observed colour");
  require_floats(observed_depth, n, "observed depth");
  require_floats(loss_values, uint64_t(slot) + 1, "loss value");

  grad_color.ensure(3 * n * sizeof(float));
  grad_depth.ensure(n * sizeof(float));
  const uint32_t groups = uint32_t(gx * gy);
  partials_.ensure(size_t(groups) * 3 * sizeof(float));

  // As color_l1_ssim_loss: SSIM only with s > 0 (and here only where it counts, color != 0).
  // The weights as the device's floats (the semantic weight is the semantic term's).
  const double s = float(weights.ssim), cw = float(weights.color), dw = float(weights.depth);
  const bool ssim = s > 0 && cw != 0;
  const double inv_values = n ? 1.0 / (3.0 * double(n)) : 0.0;
  const double inv_valid = valid_depth_pixels ? 1.0 / double(valid_depth_pixels) : 0.0;
  const float depth_mean = float(dw * inv_valid);
  const float color_mean = float(cw * (1 - s) * inv_values);
  coef_.ensure(ssim ? size_t(9 * n * sizeof(float)) : sizeof(float));

  MappingLossForwardPush fp{};
  fp.width = uint32_t(width);
  fp.height = uint32_t(height);
  fp.ssim = ssim ? 1u : 0u;
  fp.depth_grad = depth_mean;
  fp.color_grad = color_mean;
  for (int i = 0; i < kSsimTaps; ++i) fp.window[i] = window_[i];
  batch.dispatch(forward_, {{"color", &color}, {"depth", &depth}, {"obs_color", &observed_color},
                            {"obs_depth", &observed_depth}, {"grad_color", &grad_color},
                            {"grad_depth", &grad_depth}, {"coef", &coef_},
                            {"partials", &partials_}},
                 fp, uint32_t(gx), uint32_t(gy));

  if (ssim) {
    MappingLossBackwardPush bp{};
    bp.width = uint32_t(width);
    bp.height = uint32_t(height);
    bp.l1_grad = color_mean;
    bp.ssim_grad = float(cw * s * inv_values);
    for (int i = 0; i < kSsimTaps; ++i) bp.window[i] = window_[i];
    batch.dispatch(backward_, {{"color", &color}, {"obs_color", &observed_color}, {"coef", &coef_},
                               {"grad_color", &grad_color}}, bp, uint32_t(gx), uint32_t(gy));
  }

  LossReducePush rp{};
  rp.groups = n ? groups : 0u;
  rp.slot = slot;
  rp.depth_mean = depth_mean;
  rp.color_mean = color_mean;
  rp.ssim_weight = ssim && n ? float(cw * s) : 0.f;
  rp.ssim_mean = float(inv_values);
  batch.dispatch(reduce_, {{"partials", &partials_}, {"loss_values", &loss_values}}, rp, 1);
}

}  // namespace hierslam::vk
