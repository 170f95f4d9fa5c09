// The hierarchical semantic loss on the device (see semantic_loss.h and
// shaders/semantic_loss*.comp).
#include "train/vulkan/semantic_loss.h"
#include "raster/vulkan/device_quirks.h"

#include <algorithm>
#include <initializer_list>
#include <memory>
#include <string>
#include <utility>

#include <hierslam/error.h>

#include "raster/vulkan/push_constants.h"

namespace hierslam::vk {
namespace {

// shaders/semantic_loss.glsl's block sizes.
constexpr uint32_t kGroup = 256;   // HS_SL_GROUP
constexpr uint32_t kPB = 32;       // HS_SL_PB: pixels per sub-block at most
constexpr uint32_t kHCap = 512;    // HS_SL_HCAP: vec4 of staged embeddings
constexpr uint32_t kCB = 32;       // HS_SL_CB: classes per sweep step of semantic_loss_cross
constexpr uint32_t kGCap = 1536;   // HS_SL_GCAP: G block of semantic_loss_head
constexpr uint32_t kOuts = 4;      // HS_SL_OUTS: vec4 outputs per invocation of semantic_loss_head
constexpr uint32_t kMaxDims = 4 * kHCap;  // one pixel's embedding must fit the staging
// The register kernels semantic_loss_{cross,head}_d<4C>: C = 4, 8, .., 32 vec4 (D <= 128);
// wider embeddings take the wide kernels. Classes per semantic_loss_head_d* workgroup.
constexpr uint32_t kMaxRegisterVec4s = SemanticLoss::kMaxRegisterDims / 4;
constexpr uint32_t kHeadClasses = 64;

// How the head gradient's chunks are sized: at most this many loop iterations per invocation
// (lavapipe stops at 65535), at most this many pixels per chunk, and at least this many chunks
// when the image allows (parallelism on GPUs).
constexpr uint64_t kHeadLoops = 16384;
constexpr uint64_t kMaxChunkPixels = 4096;
constexpr uint64_t kMinChunks = 64;
// Scratch for the head gradient's partial sums; more chunks than fit take several dispatches.
constexpr uint64_t kHeadScratchBytes = 64ull << 20;
constexpr uint64_t kMaxSlots = 4096;
// Devices that limit loops (device_quirks.h): the largest estimated loop count accepted per
// invocation, well under the limit.
constexpr uint64_t kLoopBudget = 48000;
static_assert(kLoopBudget < quirks::kLavapipeLoopLimit);

uint64_t ceil_div(uint64_t a, uint64_t b) { return (a + b - 1) / b; }

void require_bytes(const Buffer& b, uint64_t bytes, const char* what, uint64_t count, const char* unit) {
  if (b.size() < bytes)
    throw Error(std::string("SemanticLoss: ") + what + " buffer '" + b.name() + "' holds " +
                std::to_string(b.size()) + " bytes, needs " + std::to_string(count) + " " + unit + " (" +
                std::to_string(bytes) + " bytes)");
}

std::string sizes(const SemanticLossTables& t) {
  return "D = " + std::to_string(t.dims) + ", K = " + std::to_string(t.classes) + ", L = " +
         std::to_string(t.level_offset.size());
}

}  // namespace

SemanticLoss::SemanticLoss(std::shared_ptr<Context> ctx, const SemanticLossTables& tables)
    : ctx_(ctx), tables_(tables), prepare_(ctx, "semantic_loss_prepare"), inter_(ctx, "semantic_loss_inter"),
      head_reduce_(ctx, "semantic_loss_head_reduce"), values_(ctx, "semantic_loss_values"),
      pixel_targets_(ctx, "semantic_pixel_targets"),
      tables_buf_(ctx, "semantic loss tables"), w4_(ctx, "semantic loss padded head weights"),
      stats_(ctx, "semantic loss softmax statistics"), loss_partials_(ctx, "semantic loss partial sums"),
      head_partials_(ctx, "semantic loss head gradient partial sums") {
  const SemanticLossTables& t = tables_;
  const int D = t.dims, K = t.classes;
  const size_t L = t.level_offset.size();
  if (D < 1 || K < 1) throw Error("SemanticLoss: needs D >= 1 and K >= 1, got " + sizes(t));
  if (D > int(kMaxDims))
    throw Error("SemanticLoss: D = " + std::to_string(D) + " channels is more than the " +
                std::to_string(kMaxDims) + " the shaders stage per pixel");
  if (L < 1) throw Error("SemanticLoss: the tables have no level (" + sizes(t) + ")");
  if (t.level_size.size() != L)
    throw Error("SemanticLoss: " + std::to_string(L) + " level offsets but " +
                std::to_string(t.level_size.size()) + " level sizes");
  if (t.class_code.size() != size_t(K) * L)
    throw Error("SemanticLoss: class_code holds " + std::to_string(t.class_code.size()) + " entries, K x L = " +
                std::to_string(size_t(K) * L) + " (" + sizes(t) + ")");
  uint64_t loops = uint64_t(D) + L + 2;  // semantic_loss_inter: the zeroing, the level loop
  for (size_t l = 0; l < L; ++l) {
    const int o = t.level_offset[l], n = t.level_size[l];
    if (o < 0 || n < 1 || int64_t(o) + n > D)
      throw Error("SemanticLoss: level " + std::to_string(l) + "'s block [" + std::to_string(o) + ", " +
                  std::to_string(int64_t(o) + n) + ") is not a non-empty block of the D = " + std::to_string(D) +
                  " channels");
    loops += 3 * uint64_t(n);
  }
  for (int k = 0; k < K; ++k)
    for (size_t l = 0; l < L; ++l) {
      const int c = t.class_code[size_t(k) * L + l];
      if (c < 0 || c >= t.level_size[l])
        throw Error("SemanticLoss: class " + std::to_string(k) + "'s code at level " + std::to_string(l) + " is " +
                    std::to_string(c) + ", past its block of " + std::to_string(t.level_size[l]) + " slots");
    }
  inter_loops_ = loops;
  check_loops("semantic_loss_inter", inter_loops_, 0);

  // The cross kernels: registers for C = ceil(D4 / 4) * 4 <= 32 vec4, else the wide ones.
  const uint32_t d4 = uint32_t(ceil_div(uint64_t(D), 4));
  vec4s_ = d4 <= kMaxRegisterVec4s ? uint32_t(ceil_div(d4, 4) * 4) : 0;
  const std::string suffix = vec4s_ ? "_d" + std::to_string(4 * vec4s_) : std::string("_wide");
  cross_ = std::make_unique<Kernel>(ctx, "semantic_loss_cross" + suffix);
  head_ = std::make_unique<Kernel>(ctx, "semantic_loss_head" + suffix);

  std::vector<int32_t> packed;
  packed.reserve(2 * L + t.class_code.size());
  packed.insert(packed.end(), t.level_offset.begin(), t.level_offset.end());
  packed.insert(packed.end(), t.level_size.begin(), t.level_size.end());
  packed.insert(packed.end(), t.class_code.begin(), t.class_code.end());
  tables_buf_.ensure(packed.size() * sizeof(int32_t));
  tables_buf_.upload(packed.data(), packed.size() * sizeof(int32_t));
}

void SemanticLoss::check_loops(const char* kernel, uint64_t loops, uint64_t pixels) const {
  if (!quirks::limits_loops(ctx_->info()) || loops <= kLoopBudget) return;
  throw Error(std::string("SemanticLoss: ") + kernel + " would run about " + std::to_string(loops) +
              " loop iterations per invocation for " + sizes(tables_) +
              (pixels ? ", " + std::to_string(pixels) + " pixels" : std::string()) + " on '" + ctx_->info().name +
              "' (type cpu: lavapipe stops every shader invocation's loops after 65535 iterations; "
              "this build accepts at most " + std::to_string(kLoopBudget) + ")");
}

SemanticLoss::Plan SemanticLoss::plan(uint64_t pixels, bool cross) const {
  const uint64_t D = uint64_t(tables_.dims), K = uint64_t(tables_.classes);
  const uint64_t L = tables_.level_offset.size();
  Plan p;
  p.dims4 = uint32_t(ceil_div(D, 4));
  p.vec4s = vec4s_;
  p.inter_groups = uint32_t(ceil_div(pixels, kGroup));
  p.scratch_bytes = (2 * L + K * L) * sizeof(int32_t) + uint64_t(p.inter_groups) * sizeof(float);
  p.max_loops = pixels ? inter_loops_ : 0;
  p.busiest = "semantic_loss_inter";
  if (!cross || pixels == 0) return p;

  const uint64_t d4 = p.dims4;
  uint64_t cross_loops = 0, head_loops = 0, w4_vec4s = 0;
  if (vec4s_) {
    // One invocation per pixel (cross), per class (head); the C-loops are unrolled.
    p.cross_groups = uint32_t(ceil_div(pixels, kGroup));
    p.cb2 = kHeadClasses;
    const uint64_t fit = std::min<uint64_t>(kMaxChunkPixels, std::max<uint64_t>(256, ceil_div(pixels, kMinChunks)));
    const uint64_t chunk = chunk_pixels_ ? chunk_pixels_ : fit;
    p.chunk_pixels = uint32_t(chunk);
    cross_loops = K + 4;
    head_loops = chunk + 2;
    w4_vec4s = K * vec4s_;
  } else {
    // Sub-blocks of pb pixels staged in shared memory.
    const uint64_t pb = std::min<uint32_t>(kPB, kHCap / p.dims4);
    p.pb = uint32_t(pb);
    p.cross_groups = uint32_t(ceil_div(pixels, pb));
    p.cb2 = uint32_t(std::min<uint64_t>({kGroup, kOuts * kGroup / d4, kGCap / pb, K}));
    // semantic_loss_head_wide's loops per sub-block: ra (D4 + 1) + PB + 2.
    const uint64_t ra = ceil_div(pb * p.cb2, kGroup);
    const uint64_t per_sub = ra * (d4 + 1) + pb + 2;
    const uint64_t nsub_max =
        std::max<uint64_t>(1, std::min<uint64_t>((kHeadLoops - 2) / per_sub, kMaxChunkPixels / pb));
    // At least 64 chunks when the image has them, chunks of at least ~256 pixels.
    const uint64_t fit = std::min(nsub_max, std::max(ceil_div(pixels, pb * kMinChunks), ceil_div(256, pb)));
    const uint64_t nsub = chunk_pixels_ ? ceil_div(chunk_pixels_, pb) : fit;
    p.nsub = uint32_t(nsub);
    p.chunk_pixels = uint32_t(pb * nsub);
    cross_loops = 2 * ceil_div(K, kCB) * (d4 + 1) + pb + 4;
    head_loops = nsub * per_sub + 2;
    w4_vec4s = K * d4;
  }
  p.class_blocks = uint32_t(ceil_div(K, p.cb2));
  p.chunks = uint32_t(ceil_div(pixels, p.chunk_pixels));
  const uint64_t per_slot = K * d4 * 4 + K;  // floats
  p.slots = uint32_t(std::min<uint64_t>(
      {uint64_t(p.chunks), std::max<uint64_t>(1, kHeadScratchBytes / (per_slot * sizeof(float))), kMaxSlots}));
  if (max_slots_) p.slots = std::min(p.slots, max_slots_);
  p.head_dispatches = uint32_t(ceil_div(p.chunks, p.slots));
  p.scratch_bytes += w4_vec4s * 16                       // w4
                     + pixels * 2 * sizeof(float)       // stats
                     + uint64_t(p.cross_groups) * sizeof(float)
                     + uint64_t(p.slots) * per_slot * sizeof(float);
  const uint64_t values_loops = ceil_div(p.inter_groups, kGroup) + ceil_div(p.cross_groups, kGroup) + 2;
  const std::pair<uint64_t, const char*> loops[] = {
      {cross_loops, vec4s_ ? "semantic_loss_cross_d*" : "semantic_loss_cross_wide"},
      {head_loops, vec4s_ ? "semantic_loss_head_d*" : "semantic_loss_head_wide"},
      {uint64_t(p.slots) + 1, "semantic_loss_head_reduce"},
      {values_loops, "semantic_loss_values"}};
  for (const auto& [n, kernel] : loops)
    if (n > p.max_loops) {
      p.max_loops = n;
      p.busiest = kernel;
    }
  return p;
}

void SemanticLoss::record(Batch& batch, const Buffer& semantics, const Buffer& targets, uint32_t counted,
                          int width, int height, float inter, float cross, const Buffer& head,
                          Buffer& grad_semantics, Buffer& head_grad, Buffer& values, uint32_t slot) {
  if (width < 0 || height < 0)
    throw Error("SemanticLoss: negative image size " + std::to_string(width) + "x" + std::to_string(height));
  const uint64_t P = uint64_t(width) * uint64_t(height);
  const uint64_t D = uint64_t(tables_.dims), K = uint64_t(tables_.classes);
  const bool with_cross = cross != 0.f;
  if (counted > P)
    throw Error("SemanticLoss: counted = " + std::to_string(counted) + " pixels, the image " + std::to_string(width) +
                "x" + std::to_string(height) + " has " + std::to_string(P));
  const Plan pl = plan(P, with_cross);
  const uint64_t head_floats = K * D + K;
  // The shaders index with 32-bit integers.
  if (P * D > 0xffffffffull || pl.slots * (K * pl.dims4 * 4 + K) > 0xffffffffull || head_floats > 0xffffffffull ||
      pl.class_blocks > 65535)
    throw Error("SemanticLoss: image " + std::to_string(width) + "x" + std::to_string(height) + " with " +
                sizes(tables_) + " is too large");
  require_bytes(semantics, P * D * sizeof(float), "semantics", P * D, "floats");
  require_bytes(targets, P * sizeof(int32_t), "targets", P, "int32");
  require_bytes(values, (uint64_t(slot) + 2) * sizeof(float), "values", uint64_t(slot) + 2, "floats");
  if (with_cross) require_bytes(head, head_floats * sizeof(float), "head", head_floats, "floats");

  grad_semantics.ensure(P * D * sizeof(float));
  if (with_cross) head_grad.ensure(head_floats * sizeof(float));
  loss_partials_.ensure((uint64_t(pl.inter_groups) + pl.cross_groups) * sizeof(float));

  if (counted == 0 || P == 0) {  // everything zero
    if (P) batch.fill(grad_semantics, 0u, P * D * sizeof(float));
    if (with_cross) batch.fill(head_grad, 0u, head_floats * sizeof(float));
    SemanticValuesPush vp{0, 0, 0, slot, 0.f};
    batch.dispatch(values_, {{"partials", &loss_partials_}, {"values", &values}}, vp, 1);
    return;
  }
  check_loops(pl.busiest, pl.max_loops, P);

  const double n = double(counted);
  const float inter_scale = float(double(inter) / n), cross_scale = float(double(cross) / n);

  uint32_t gx, gy;
  SemanticInterPush ip{uint32_t(P), uint32_t(D), uint32_t(tables_.level_offset.size()), uint32_t(K), pl.inter_groups,
               inter_scale};
  batch.groups_for(inter_, P, gx, gy);
  batch.dispatch(inter_,
                 {{"semantics", &semantics}, {"targets", &targets}, {"tables", &tables_buf_},
                  {"grad", &grad_semantics}, {"partials", &loss_partials_}},
                 ip, gx, gy);

  if (with_cross) record_cross(batch, pl, semantics, targets, head, grad_semantics, head_grad, P, cross_scale);

  SemanticValuesPush vp{pl.inter_groups, pl.inter_groups, pl.cross_groups, slot, float(counted)};
  batch.dispatch(values_, {{"partials", &loss_partials_}, {"values", &values}}, vp, 1);
}

void SemanticLoss::record_sampled_targets(Batch& batch, const Buffer& targets, uint32_t pixels,
                                          const raster::SemanticPixelSet& set, Buffer& sampled) {
  require_bytes(targets, uint64_t(pixels) * sizeof(int32_t), "targets", pixels, "int32");
  sampled.ensure(uint64_t(pixels) * sizeof(int32_t));
  if (pixels == 0) return;
  SemanticPixelTargetsPush push{pixels, set.width, set.tiles_x, set.key, set.threshold};
  batch.dispatch_items(pixel_targets_, {{"targets", &targets}, {"sampled", &sampled}}, push, pixels);
}

// The cross term's kernels: the padded head (prepare), dL/dh and the loss per pixel (cross),
// dL/dF in slots of chunks (head, as many dispatches as the slots need) and their sum
// (head_reduce).
void SemanticLoss::record_cross(Batch& batch, const Plan& pl, const Buffer& semantics, const Buffer& targets,
                                const Buffer& head, Buffer& grad_semantics, Buffer& head_grad, uint64_t P,
                                float cross_scale) {
  const uint64_t D = uint64_t(tables_.dims), K = uint64_t(tables_.classes);
  const uint64_t head_floats = K * D + K;
  uint32_t gx, gy;
  const uint32_t stride4 = vec4s_ ? vec4s_ : pl.dims4;
  w4_.ensure(K * stride4 * 4 * sizeof(float));
  stats_.ensure(P * 2 * sizeof(float));
  const uint64_t per_slot = K * pl.dims4 * 4 + K;
  head_partials_.ensure(uint64_t(pl.slots) * per_slot * sizeof(float));

  SemanticPreparePush pp{uint32_t(D), pl.dims4, uint32_t(K), stride4};
  batch.dispatch_items(prepare_, {{"head", &head}, {"w4", &w4_}}, pp, K * stride4);

  batch.groups_for(*cross_, uint64_t(pl.cross_groups) * kGroup, gx, gy);
  const std::initializer_list<Binding> cross_buffers = {{"semantics", &semantics}, {"targets", &targets},
                                                        {"head", &head},           {"w4", &w4_},
                                                        {"grad", &grad_semantics}, {"stats", &stats_},
                                                        {"partials", &loss_partials_}};
  if (vec4s_) {
    SemanticCrossPush cp{uint32_t(P), uint32_t(D), pl.dims4, uint32_t(K), pl.cross_groups, pl.inter_groups, cross_scale};
    batch.dispatch(*cross_, cross_buffers, cp, gx, gy);
  } else {
    SemanticCrossWidePush cp{uint32_t(P),        uint32_t(D),     pl.dims4,   uint32_t(K),
                     pl.pb,              pl.cross_groups, pl.inter_groups, cross_scale};
    batch.dispatch(*cross_, cross_buffers, cp, gx, gy);
  }

  const std::initializer_list<Binding> head_buffers = {{"semantics", &semantics}, {"targets", &targets},
                                                       {"head", &head},           {"w4", &w4_},
                                                       {"stats", &stats_},        {"partials", &head_partials_}};
  for (uint32_t base = 0; base < pl.chunks; base += pl.slots) {
    const uint32_t n = std::min(pl.slots, pl.chunks - base), accumulate = base > 0 ? 1u : 0u;
    if (vec4s_) {
      SemanticHeadPush hp{uint32_t(P), uint32_t(D), pl.dims4, uint32_t(K), pl.chunk_pixels,
                  base,        pl.slots,    accumulate, cross_scale};
      batch.dispatch(*head_, head_buffers, hp, n, pl.class_blocks);
    } else {
      SemanticHeadWidePush hp{uint32_t(P), uint32_t(D), pl.dims4,   uint32_t(K), pl.pb, pl.cb2,
                      pl.nsub,     base,        pl.slots, accumulate,  cross_scale};
      batch.dispatch(*head_, head_buffers, hp, n, pl.class_blocks);
    }
  }
  SemanticHeadReducePush rp{uint32_t(D), pl.dims4, uint32_t(K), pl.slots};
  batch.dispatch_items(head_reduce_, {{"partials", &head_partials_}, {"head_grad", &head_grad}}, rp, head_floats);
}

}  // namespace hierslam::vk
