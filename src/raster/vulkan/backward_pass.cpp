// The backward pass on the device: dispatches and the host side (see backward_pass.h).
#include "raster/vulkan/backward_pass.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <hierslam/error.h>

#include "core/environment.h"
#include "raster/cpu/pipeline.h"
#include "raster/input_checks.h"
#include "raster/vulkan/device_quirks.h"

namespace hierslam::vk {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}



// Uploads a gradient image (if any) and says whether there was one.
bool upload_image(Buffer& b, const ImageF& im) {
  b.ensure(im.data.size() * sizeof(float));
  if (im.empty()) return false;
  b.upload(im.data.data(), im.data.size() * sizeof(float));
  return true;
}

template <typename T>
void download_vector(const Buffer& b, std::vector<T>& v, size_t count) {
  v.resize(count);
  if (count) b.download(v.data(), count * sizeof(T));
}

// What the deterministic blend needs: partials indexed by subgroup in a shared array sized for
// 64 subgroups of a 256-invocation workgroup (blend_backward.comp HS_MAX_SUBGROUPS).
constexpr uint32_t kMinRecordSubgroup = HS_TILE_PIXELS / 64;

// On a device that limits loops (device_quirks.h) the backward blend handles each tile's list
// in windows of keys, one dispatch each, so that an invocation stays far below the limit:
// about 2 loop iterations per key plus 2 per semantic channel (the constant loops are
// unrolled), within a budget of under half the limit. Other devices: one window.
constexpr size_t kBackwardLoopBudget = 30000;
static_assert(kBackwardLoopBudget < quirks::kLavapipeLoopLimit / 2);

uint32_t keys_per_pass(const DeviceInfo& info, int grad_dims, bool records, size_t RW) {
  if (const uint32_t forced = quirks::forced_keys_per_pass()) return forced;
  if (!quirks::limits_loops(info)) return 0xffffffffu;
  const size_t per_key = 4 + 2 * size_t(grad_dims) + (records ? (RW + 15) / 16 + 1 : 0);
  return uint32_t(std::max<size_t>(64, kBackwardLoopBudget / per_key));
}

}  // namespace

BackwardPass::BackwardPass(std::shared_ptr<Context> ctx)
    : ctx_(ctx),
      project_(ctx, "project_backward"),
      pose_reduce_(ctx, "pose_reduce"),
      batch_(ctx),
      grad_color_(ctx, "grad color"),
      grad_depth_(ctx, "grad depth"),
      grad_silhouette_(ctx, "grad silhouette"),
      grad_semantics_(ctx, "grad semantics"),
      sums_(ctx, "gradient records"),
      out_means_(ctx, "dL/dmeans"),
      out_log_radii_(ctx, "dL/dlog_radii"),
      out_colors_(ctx, "dL/dcolors"),
      out_opacity_logits_(ctx, "dL/dopacity_logits"),
      out_semantics_(ctx, "dL/dsemantics"),
      pose_partials_(ctx, "pose partials"),
      pose_(ctx, "dL/dpose"),
      pixel_state_(ctx, "backward pixel state"),
      tangents_(ctx, "pose tangents"),
      jacobian_(ctx, "pose jacobian") {}

BackwardPass::~BackwardPass() = default;

// Pipelines are built on first use: a device without float atomics never builds the atomic
// variant (its SPIR-V declares a capability such a device may not accept).
Kernel& BackwardPass::blend_kernel(bool deterministic, bool cas) {
  std::unique_ptr<Kernel>& k = deterministic ? blend_records_ : cas ? blend_cas_ : blend_atomic_;
  if (!k)
    k = std::make_unique<Kernel>(ctx_, deterministic ? "blend_backward_records"
                                       : cas         ? "blend_backward_cas"
                                                     : "blend_backward");
  return *k;
}

void BackwardPass::record_blend(Batch& b, VulkanState& s, const DeviceGradInput& grad,
                                const RasterSettings& settings, const std::vector<int32_t>* last_index) {
  const int W = s.width, H = s.height;
  // Without rendered semantic channels their gradient is zero: as on the CPU
  // (cpu::render_backward), the stages then see a map without embeddings (records of 10
  // values) and the semantic gradient stays empty.
  const int D = s.semantics_rendered ? s.D : 0;
  const bool deterministic = settings.deterministic || env::flag("HIERSLAM_VULKAN_DETERMINISTIC");
  const bool cas = !ctx_->info().float_atomic_add || env::flag("HIERSLAM_VULKAN_NO_FLOAT_ATOMICS");
  if (deterministic && ctx_->info().subgroup_size && ctx_->info().subgroup_size < kMinRecordSubgroup)
    throw Error("vulkan backward: deterministic mode needs subgroups of at least " +
                std::to_string(kMinRecordSubgroup) + " invocations; '" + ctx_->info().name +
                "' has " + std::to_string(ctx_->info().subgroup_size));
  deterministic_ = deterministic;
  // A record: the CPU's fixed part, then the D semantic values (blend_backward.comp).
  const size_t N = s.N, RW = size_t(cpu::kRecordFixed + D);
  const bool has_sem = s.semantics_rendered && grad.semantics;

  BlendBackwardPush bp{};
  bp.width = uint32_t(W);
  bp.height = uint32_t(H);
  bp.tiles_x = uint32_t(s.tiles_x);
  bp.semantic_dims = uint32_t(D);
  bp.has_color = grad.color != nullptr;
  bp.has_depth = grad.depth != nullptr;
  bp.has_silhouette = grad.silhouette != nullptr;
  bp.grad_dims = has_sem ? uint32_t(D) : 0u;
  bp.semantic_key = s.semantic_pixels.key;
  bp.semantic_threshold = s.semantic_pixels.threshold;
  // Absent gradients bind the (empty) upload buffers: the shader reads none of them.
  const Buffer* g_color = grad.color ? grad.color : &grad_color_;
  const Buffer* g_depth = grad.depth ? grad.depth : &grad_depth_;
  const Buffer* g_silhouette = grad.silhouette ? grad.silhouette : &grad_silhouette_;
  const Buffer* g_semantics = has_sem ? grad.semantics : &grad_semantics_;
  for (Buffer* unused : {&grad_color_, &grad_depth_, &grad_silhouette_, &grad_semantics_}) unused->ensure(0);
  const size_t sum_floats = (deterministic ? s.K : N) * RW;
  sums_.ensure(sum_floats * sizeof(float));
  b.fill(sums_, 0u, sum_floats * sizeof(float));  // records of keys no pixel reaches stay zero
  bp.pass_keys = keys_per_pass(ctx_->info(), int(bp.grad_dims), deterministic, RW);
  // The windows: enough for the longest list any pixel reaches, the largest last_index (read
  // from the device when the caller has no host image). Without windows, or when all the keys
  // fit one window (last_index <= K), one pass.
  uint32_t passes = 1;
  if (bp.pass_keys != 0xffffffffu && s.K > bp.pass_keys) {
    std::vector<int32_t> device_last;
    if (!last_index || last_index->size() != size_t(W) * H) {
      download_vector(s.last_index, device_last, size_t(W) * H);
      last_index = &device_last;
    }
    int32_t live = 0;
    for (int32_t v : *last_index) live = std::max(live, v);
    passes = live ? uint32_t((uint64_t(live) + bp.pass_keys - 1) / bp.pass_keys) : 1u;
  }
  pixel_state_.ensure(passes > 1 ? size_t(W) * H * 2 * sizeof(float) : 0);
  Kernel& blend = blend_kernel(deterministic, cas);
  for (uint32_t pass = 0; pass < passes; ++pass) {
    bp.pass = pass;
    bp.last_pass = pass + 1 == passes;
    b.dispatch(blend,
               {{"tile_ranges", &s.tile_ranges}, {"slots", &s.slots},
                {"slot_owner", &s.slot_owner}, {"mean2d", &s.mean2d}, {"conic", &s.conic},
                {"opacity", &s.opacity}, {"p_cam", &s.p_cam}, {"colors", &s.map->colors},
                {"semantics", &s.map->semantics}, {"final_T", &s.final_T},
                {"last_index", &s.last_index}, {"grad_color", g_color}, {"grad_depth", g_depth},
                {"grad_silhouette", g_silhouette}, {"grad_semantics", g_semantics},
                {"sums", &sums_}, {"pixel_state", &pixel_state_}},
               bp, uint32_t(s.tiles_x), uint32_t(s.tiles_y));
  }
}

void BackwardPass::record_project(Batch& b, VulkanState& s) {
  const int D = s.semantics_rendered ? s.D : 0;
  const size_t N = s.N;
  ProjectBackwardPush pp{};
  pp.count = uint32_t(N);
  pp.semantic_dims = uint32_t(D);
  pp.use_records = deterministic_ ? 1u : 0u;
  pp.camera = s.camera;
  out_means_.ensure(3 * N * sizeof(float));
  out_log_radii_.ensure(N * sizeof(float));
  out_colors_.ensure(3 * N * sizeof(float));
  out_opacity_logits_.ensure(N * sizeof(float));
  out_semantics_.ensure(size_t(D) * N * sizeof(float));
  uint32_t gx = 0, gy = 0;
  b.groups_for(project_, N, gx, gy);
  const uint32_t partials = gx * gy;
  pose_partials_.ensure(6 * size_t(partials) * sizeof(float));
  pose_.ensure(6 * sizeof(float));
  b.dispatch(project_,
             {{"offsets", &s.offsets}, {"sums", &sums_}, {"tiles_touched", &s.tiles_touched},
              {"p_cam", &s.p_cam}, {"conic", &s.conic}, {"opacity", &s.opacity},
              {"log_radii", &s.map->log_radii}, {"grad_means", &out_means_},
              {"grad_log_radii", &out_log_radii_}, {"grad_colors", &out_colors_},
              {"grad_opacity_logits", &out_opacity_logits_}, {"grad_semantics", &out_semantics_},
              {"pose_partials", &pose_partials_}},
             pp, gx, gy);
  b.dispatch(pose_reduce_, {{"pose_partials", &pose_partials_}, {"pose", &pose_}}, PoseReducePush{partials}, 1);
}

void BackwardPass::record(Batch& batch, VulkanState& state, const DeviceGradInput& grad,
                          const RasterSettings& settings, const std::vector<int32_t>* last_index) {
  record_blend(batch, state, grad, settings, last_index);
  record_project(batch, state);
}

DeviceGradients BackwardPass::gradients() const {
  return {out_means_, out_log_radii_, out_colors_, out_opacity_logits_, out_semantics_, pose_};
}

MapGradients BackwardPass::run(VulkanState& s, const RenderGradInput& grad, const RasterSettings& settings) {
  const int W = s.width, H = s.height;
  const int D = s.semantics_rendered ? s.D : 0;
  raster::check_grad_image(grad.color, "color", W, H, 3);
  raster::check_grad_image(grad.depth, "depth", W, H, 1);
  raster::check_grad_image(grad.silhouette, "silhouette", W, H, 1);
  if (s.semantics_rendered) raster::check_grad_image(grad.semantics, "semantics", W, H, D);
  const size_t N = s.N;
  Batch& b = batch_;

  // (1) output gradients up, blend_backward.
  auto t0 = Clock::now();
  DeviceGradInput in;
  if (upload_image(grad_color_, grad.color)) in.color = &grad_color_;
  if (upload_image(grad_depth_, grad.depth)) in.depth = &grad_depth_;
  if (upload_image(grad_silhouette_, grad.silhouette)) in.silhouette = &grad_silhouette_;
  if (s.semantics_rendered && upload_image(grad_semantics_, grad.semantics)) in.semantics = &grad_semantics_;
  record_blend(b, s, in, settings, &s.blend.last_index.data);
  b.submit_and_wait();
  MapGradients out;
  out.blend_ms = ms_since(t0);

  // (2) project_backward + pose_reduce, then the gradients down.
  t0 = Clock::now();
  record_project(b, s);
  b.submit_and_wait();
  download_vector(out_means_, out.means, 3 * N);
  download_vector(out_log_radii_, out.log_radii, N);
  download_vector(out_colors_, out.colors, 3 * N);
  download_vector(out_opacity_logits_, out.opacity_logits, N);
  if (D) download_vector(out_semantics_, out.semantics, size_t(D) * N);
  float pose[6];
  pose_.download(pose, sizeof pose);
  for (int k = 0; k < 6; ++k) out.pose[k] = pose[k];
  out.project_ms = ms_since(t0);
  return out;
}

// The forward-mode pose pass: pose_tangents (per Gaussian) then pose_jacobian (per tile), on
// the forward's projection, bins and last_index still on the device.
PoseJacobian BackwardPass::pose_jacobian(VulkanState& s, int stride) {
  if (stride < 1) throw Error("rasterizer pose_jacobian: stride must be >= 1");
  const auto t0 = Clock::now();
  if (!pose_tangents_) pose_tangents_ = std::make_unique<Kernel>(ctx_, "pose_tangents");
  if (!pose_blend_) pose_blend_ = std::make_unique<Kernel>(ctx_, "pose_jacobian");
  const size_t N = s.N, pixels = size_t(s.width) * s.height;
  constexpr size_t JW = PoseJacobian::kWidth;
  tangents_.ensure(36 * N * sizeof(float));
  jacobian_.ensure(JW * pixels * sizeof(float));
  Batch& b = batch_;
  const PoseTangentsPush tp{s.camera, uint32_t(N)};
  b.dispatch_items(*pose_tangents_, {{"tiles_touched", &s.tiles_touched}, {"p_cam", &s.p_cam},
                                     {"conic", &s.conic}, {"log_radii", &s.map->log_radii},
                                     {"tangents", &tangents_}},
                   tp, N);
  b.fill(jacobian_, 0u, JW * pixels * sizeof(float));  // the pixels the stride skips are 0
  const PoseJacobianPush jp{uint32_t(s.width), uint32_t(s.height), uint32_t(s.tiles_x), uint32_t(stride)};
  b.dispatch(*pose_blend_,
             {{"tile_ranges", &s.tile_ranges}, {"slots", &s.slots}, {"slot_owner", &s.slot_owner},
              {"mean2d", &s.mean2d}, {"conic", &s.conic}, {"opacity", &s.opacity},
              {"p_cam", &s.p_cam}, {"colors", &s.map->colors}, {"last_index", &s.last_index},
              {"tangents", &tangents_}, {"jacobian", &jacobian_}},
             jp, uint32_t(s.tiles_x), uint32_t(s.tiles_y));
  b.submit_and_wait();

  PoseJacobian out;
  out.stride = stride;
  out.image = ImageF(s.width, s.height, int(JW));
  jacobian_.download(out.image.data.data(), out.image.data.size() * sizeof(float));
  out.ms = ms_since(t0);
  return out;
}

}  // namespace hierslam::vk
