// The forward pass: dispatches and the host side of the stages.
#include "raster/vulkan/forward_pass.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <hierslam/error.h>

#include "raster/input_checks.h"
#include "raster/raster_constants.h"
#include "raster/vulkan/device_quirks.h"

namespace hierslam::vk {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void download_image(const Buffer& b, ImageF& im, int w, int h, int c) {
  im = ImageF(w, h, c);
  b.download(im.data.data(), im.data.size() * sizeof(float));
}

}  // namespace

CameraBlock camera_push(const Camera& camera, const RasterSettings& settings) {
  raster::check_camera(camera);
  const Intrinsics& k = camera.intrinsics;
  CameraBlock c;
  c.intrinsics = glm::vec4(float(k.fx), float(k.fy), float(k.cx), float(k.cy));
  c.size = glm::uvec2(uint32_t(k.width), uint32_t(k.height));
  for (int col = 0; col < 4; ++col)
    for (int r = 0; r < 4; ++r) c.world_to_camera[col][r] = float(camera.world_to_camera(r, col));
  c.near_plane = settings.near_plane;
  return c;
}

uint32_t ForwardPass::blend_window(int render_dims) const {
  // On a device that limits loops (device_quirks.h), measured: about 2 loop iterations per key
  // of the list (the key loop and the batch loop), and per blended key (at most
  // ln(1e-4) / ln(1 - 1/255) = 2344 per pixel) about 2 (D / 4 + 3) for the semantic channels,
  // within a budget a little under the limit. Other devices blend every list in one dispatch.
  constexpr long kForwardLoopBudget = 60000;
  static_assert(kForwardLoopBudget < long(quirks::kLavapipeLoopLimit));
  if (const uint32_t forced = quirks::forced_keys_per_pass()) return forced;
  if (!quirks::limits_loops(ctx_->info())) return std::numeric_limits<uint32_t>::max();
  const long budget = kForwardLoopBudget - (render_dims ? 2 * 2344L * (render_dims / 4 + 3) : 0);
  return uint32_t(std::max(1024L, budget / 2));
}

ForwardPass::ForwardPass(std::shared_ptr<Context> ctx)
    : ctx_(ctx),
      project_(ctx, "project_gaussians"),
      emit_(ctx, "emit_keys"),
      ranges_(ctx, "tile_ranges"),
      blend_(ctx, "blend_forward"),
      scan_(ctx),
      sort_(ctx),
      batch_(ctx) {}

void ForwardPass::run(VulkanState& s, bool render_semantics, RenderResult& out, bool download_images,
                      const SemanticPixelSample& semantic_pixels) {
  begin(s, render_semantics, semantic_pixels);
  auto t0 = Clock::now();
  record_project(s);
  batch_.submit_and_wait();
  out.stats.project_ms = ms_since(t0);

  t0 = Clock::now();
  uint32_t visible = 0;
  s.K = count_keys(s, &visible);
  out.stats.sort_ms = ms_since(t0);

  t0 = Clock::now();
  record_keys(s);
  batch_.submit_and_wait();
  out.stats.sort_ms += ms_since(t0);

  t0 = Clock::now();
  blend(s);
  const size_t pairs = download_images ? read_outputs(s, out) : 0;
  out.stats.blend_ms = ms_since(t0);

  out.stats.gaussians = s.N;
  out.stats.visible = visible;
  out.stats.intersections = s.K;
  out.stats.pairs = pairs;
}

void ForwardPass::begin(VulkanState& s, bool render_semantics, const SemanticPixelSample& semantic_pixels) {
  const DeviceMap& map = *s.map;
  const size_t N = map.count();
  if (N >= std::numeric_limits<uint32_t>::max())
    throw Error("vulkan rasterizer: " + std::to_string(N) + " Gaussians exceed 2^32 - 1");
  s.N = N;
  s.D = map.semantic_dims();
  s.width = int(s.camera.size.x);
  s.height = int(s.camera.size.y);
  s.tiles_x = (s.width + HS_TILE_SIZE - 1) / HS_TILE_SIZE;
  s.tiles_y = (s.height + HS_TILE_SIZE - 1) / HS_TILE_SIZE;
  s.tiles = size_t(s.tiles_x) * s.tiles_y;
  s.semantics_rendered = render_semantics && s.D > 0;
  s.semantic_pixels = raster::SemanticPixelSet::of(semantic_pixels, s.width, s.height);
}

// (1) project + cull, one invocation per Gaussian.
void ForwardPass::record_project(VulkanState& s) {
  const DeviceMap& map = *s.map;
  const size_t N = s.N;
  s.p_cam.ensure_of<float>(3 * N);
  s.mean2d.ensure_of<float>(2 * N);
  s.cov2d.ensure_of<float>(3 * N);
  s.conic.ensure_of<float>(3 * N);
  s.opacity.ensure_of<float>(N);
  s.pixel_box.ensure_of<int32_t>(4 * N);
  s.tiles_touched.ensure_of<uint32_t>(N);
  s.counters.ensure_of<uint32_t>(4);
  batch_.fill(s.counters, 0, 4 * sizeof(uint32_t));
  batch_.dispatch_items(project_,
                        {{"means", &map.means}, {"log_radii", &map.log_radii},
                         {"opacity_logits", &map.opacity_logits}, {"p_cam", &s.p_cam},
                         {"mean2d", &s.mean2d}, {"cov2d", &s.cov2d}, {"conic", &s.conic},
                         {"opacity", &s.opacity}, {"pixel_box", &s.pixel_box},
                         {"tiles_touched", &s.tiles_touched}, {"counters", &s.counters}},
                        ProjectPush{s.camera, uint32_t(N)}, N);
}

// (2) the exclusive scan of the tiles touched (submitted here); K = offsets[N], the key count
// the host needs to size the key buffers. Checks that the keys fit the device.
uint64_t ForwardPass::count_keys(VulkanState& s, uint32_t* visible) {
  const size_t N = s.N;
  s.offsets.ensure_of<uint32_t>(N + 1);
  scan_.record(batch_, s.tiles_touched, s.offsets, uint32_t(N), uint32_t(N + 1));
  batch_.submit_and_wait();
  uint32_t K32 = 0;
  s.offsets.download(&K32, sizeof K32, N * sizeof(uint32_t));
  s.counters.download(visible, sizeof *visible);
  uint64_t K = K32;
  // 32-bit offsets: a frame with 2^32 or more intersections would wrap. Only when that is
  // possible at all (N times the tile count) are the counts summed again in 64 bits.
  if (uint64_t(N) * s.tiles > std::numeric_limits<uint32_t>::max()) {
    std::vector<uint32_t> touched(N);
    s.tiles_touched.download(touched.data(), N * sizeof(uint32_t));
    K = std::accumulate(touched.begin(), touched.end(), uint64_t(0));
  }
  if (K > std::numeric_limits<uint32_t>::max())
    throw Error("rasterizer: " + std::to_string(K) + " tile intersections exceed the 2^32 key slots of one frame");
  const uint64_t range = ctx_->info().max_storage_buffer_range;
  if (8 * K > range || 16 * uint64_t(N) > range)
    throw Error("vulkan rasterizer: " + std::to_string(K) + " keys of " + std::to_string(N) +
                " Gaussians need buffers above the device's storage buffer range (" +
                std::to_string(range) + " bytes)");
  return K;
}

// (3) the keys (depth bits, tile) of every intersection, their sort, each tile's range.
void ForwardPass::record_keys(VulkanState& s) {
  const size_t N = s.N, K = s.K;
  s.keys.ensure_of<uint32_t>(2 * K);
  s.slots.ensure_of<uint32_t>(K);
  s.slot_owner.ensure_of<uint32_t>(K);
  s.tile_ranges.ensure_of<uint32_t>(2 * s.tiles);
  batch_.dispatch_items(emit_, {{"tiles_touched", &s.tiles_touched}, {"pixel_box", &s.pixel_box},
                                {"p_cam", &s.p_cam}, {"offsets", &s.offsets}, {"keys", &s.keys},
                                {"slots", &s.slots}, {"slot_owner", &s.slot_owner}},
                        EmitKeysPush{uint32_t(N), uint32_t(s.tiles_x)}, N);
  sort_.record(batch_, s.keys, s.slots, uint32_t(K), uint32_t(s.tiles));
  batch_.fill(s.tile_ranges, 0, 2 * s.tiles * sizeof(uint32_t));
  batch_.dispatch_items(ranges_, {{"keys", &s.keys}, {"tile_ranges", &s.tile_ranges}}, TileRangesPush{uint32_t(K)}, K);
}

// (4) the blend, one workgroup per tile: one dispatch, or on a device that limits loops one per
// window of keys of the longest tile list (submitted here).
void ForwardPass::blend(VulkanState& s) {
  const DeviceMap& map = *s.map;
  const size_t pixels = size_t(s.width) * s.height, K = s.K;
  const int RD = s.semantics_rendered ? s.D : 0;
  s.color.ensure_of<float>(3 * pixels);
  s.depth.ensure_of<float>(pixels);
  s.silhouette.ensure_of<float>(pixels);
  s.semantics.ensure_of<float>(pixels * size_t(RD));
  s.final_T.ensure_of<float>(pixels);
  s.last_index.ensure_of<int32_t>(pixels);
  s.tile_pairs.ensure_of<uint32_t>(s.tiles);
  BlendForwardPush push{uint32_t(s.width), uint32_t(s.height), uint32_t(s.tiles_x), uint32_t(RD),
                        uint32_t(s.D), 0, 0, 1, 0, s.semantic_pixels.key, s.semantic_pixels.threshold};
  const uint32_t window = blend_window(RD);
  uint32_t longest = 0;  // longest tile list: needed only when windows are shorter than K
  if (window < K) {
    std::vector<uint32_t> ranges(2 * s.tiles);
    s.tile_ranges.download(ranges.data(), ranges.size() * sizeof(uint32_t));
    for (size_t t = 0; t < s.tiles; ++t) longest = std::max(longest, ranges[2 * t + 1] - ranges[2 * t]);
  }
  for (uint32_t w0 = 0;; w0 += window) {
    push.window_begin = w0;
    push.window_end = window >= K ? uint32_t(K) : w0 + window;
    push.first_window = w0 == 0;
    push.last_window = window >= K || uint64_t(w0) + window >= longest;
    batch_.dispatch(blend_,
                    {{"tile_ranges", &s.tile_ranges}, {"slots", &s.slots},
                     {"slot_owner", &s.slot_owner}, {"mean2d", &s.mean2d}, {"conic", &s.conic},
                     {"opacity", &s.opacity}, {"p_cam", &s.p_cam}, {"colors", &map.colors},
                     {"semantics", &map.semantics}, {"color_out", &s.color},
                     {"depth_out", &s.depth}, {"silhouette_out", &s.silhouette},
                     {"semantics_out", &s.semantics}, {"final_T", &s.final_T},
                     {"last_index", &s.last_index}, {"tile_pairs", &s.tile_pairs},
                     {"pixel_box", &s.pixel_box}},
                    push, uint32_t(s.tiles_x), uint32_t(s.tiles_y));
    if (push.last_window) break;
  }
  batch_.submit_and_wait();
}

// The images into `out`; returns the blended pairs (a statistic for callers of forward(): the
// device loops skip this read).
size_t ForwardPass::read_outputs(VulkanState& s, RenderResult& out) {
  const int W = s.width, H = s.height, RD = s.semantics_rendered ? s.D : 0;
  download_image(s.color, out.color, W, H, 3);
  download_image(s.depth, out.depth, W, H, 1);
  download_image(s.silhouette, out.silhouette, W, H, 1);
  if (RD) download_image(s.semantics, out.semantics, W, H, RD);
  else out.semantics = ImageF();
  // The blend record stays with the state (the backward pass sizes its windows by last_index).
  download_image(s.final_T, s.blend.final_T, W, H, 1);
  s.blend.last_index = ImageI32(W, H, 1);
  s.last_index.download(s.blend.last_index.data.data(), s.blend.last_index.data.size() * sizeof(int32_t));
  std::vector<uint32_t> tile_pairs(s.tiles);
  s.tile_pairs.download(tile_pairs.data(), tile_pairs.size() * sizeof(uint32_t));
  return std::accumulate(tile_pairs.begin(), tile_pairs.end(), size_t(0));
}

}  // namespace hierslam::vk
