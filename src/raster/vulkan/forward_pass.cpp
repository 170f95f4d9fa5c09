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

void ForwardPass::run(VulkanState& s, bool render_semantics, RenderResult& out, bool download_images) {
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
  const size_t pixels = size_t(s.width) * s.height;
  Batch& b = batch_;

  // (1) project + cull
  auto t0 = Clock::now();
  s.p_cam.ensure(12 * N);
  s.mean2d.ensure(8 * N);
  s.cov2d.ensure(12 * N);
  s.conic.ensure(12 * N);
  s.opacity.ensure(4 * N);
  s.pixel_box.ensure(16 * N);
  s.tiles_touched.ensure(4 * N);
  s.counters.ensure(16);
  b.fill(s.counters, 0, 16);
  b.dispatch_items(project_,
                   {&map.means, &map.log_radii, &map.opacity_logits, &s.p_cam, &s.mean2d, &s.cov2d,
                    &s.conic, &s.opacity, &s.pixel_box, &s.tiles_touched, &s.counters},
                   ProjectPush{s.camera, uint32_t(N)}, N);
  b.submit_and_wait();
  out.stats.project_ms = ms_since(t0);

  // (2) exclusive scan of the tiles touched; K = offsets[N]
  t0 = Clock::now();
  s.offsets.ensure(4 * (N + 1));
  scan_.record(b, s.tiles_touched, s.offsets, uint32_t(N), uint32_t(N + 1));
  b.submit_and_wait();
  uint32_t K32 = 0, visible = 0;
  s.offsets.download(&K32, 4, 4 * N);
  s.counters.download(&visible, 4);
  uint64_t K = K32;
  // 32-bit offsets: a frame with 2^32 or more intersections would wrap. Only when that is
  // possible at all (N times the tile count) are the counts summed again in 64 bits.
  if (uint64_t(N) * s.tiles > std::numeric_limits<uint32_t>::max()) {
    std::vector<uint32_t> touched(N);
    s.tiles_touched.download(touched.data(), 4 * N);
    K = std::accumulate(touched.begin(), touched.end(), uint64_t(0));
  }
  if (K > std::numeric_limits<uint32_t>::max())
    throw Error("rasterizer: " + std::to_string(K) + " tile intersections exceed the 2^32 key slots of one frame");
  s.K = K;
  const uint64_t range = ctx_->info().max_storage_buffer_range;
  if (8 * K > range || 16 * uint64_t(N) > range)
    throw Error("vulkan rasterizer: " + std::to_string(K) + " keys of " + std::to_string(N) +
                " Gaussians need buffers above the device's storage buffer range (" +
                std::to_string(range) + " bytes)");

  // (3) keys, sort, tile ranges
  s.keys.ensure(8 * K);
  s.slots.ensure(4 * K);
  s.slot_owner.ensure(4 * K);
  s.tile_ranges.ensure(8 * s.tiles);
  const EmitKeysPush emit_push{uint32_t(N), uint32_t(s.tiles_x)};
  b.dispatch_items(emit_, {&s.tiles_touched, &s.pixel_box, &s.p_cam, &s.offsets, &s.keys, &s.slots, &s.slot_owner},
                   emit_push, N);
  sort_.record(b, s.keys, s.slots, uint32_t(K), uint32_t(s.tiles));
  b.fill(s.tile_ranges, 0, 8 * s.tiles);
  const TileRangesPush ranges_push{uint32_t(K)};
  b.dispatch_items(ranges_, {&s.keys, &s.tile_ranges}, ranges_push, K);
  b.submit_and_wait();
  out.stats.sort_ms += ms_since(t0);

  // (4) blend
  t0 = Clock::now();
  const int RD = s.semantics_rendered ? s.D : 0;
  s.color.ensure(12 * pixels);
  s.depth.ensure(4 * pixels);
  s.silhouette.ensure(4 * pixels);
  s.semantics.ensure(4 * pixels * size_t(RD));
  s.final_T.ensure(4 * pixels);
  s.last_index.ensure(4 * pixels);
  s.tile_pairs.ensure(4 * s.tiles);
  BlendForwardPush blend_push{uint32_t(s.width), uint32_t(s.height), uint32_t(s.tiles_x), uint32_t(RD),
                              uint32_t(s.D), 0, 0, 1, 0};
  const uint32_t window = blend_window(RD);
  uint32_t longest = 0;  // longest tile list: needed only when windows are shorter than K
  if (window < K) {
    std::vector<uint32_t> ranges(2 * s.tiles);
    s.tile_ranges.download(ranges.data(), 8 * s.tiles);
    for (size_t t = 0; t < s.tiles; ++t) longest = std::max(longest, ranges[2 * t + 1] - ranges[2 * t]);
  }
  for (uint32_t w0 = 0;; w0 += window) {
    blend_push.window_begin = w0;
    blend_push.window_end = window >= K ? uint32_t(K) : w0 + window;
    blend_push.first_window = w0 == 0;
    blend_push.last_window = window >= K || uint64_t(w0) + window >= longest;
    b.dispatch(blend_,
               {&s.tile_ranges, &s.slots, &s.slot_owner, &s.mean2d, &s.conic, &s.opacity, &s.p_cam,
                &map.colors, &map.semantics, &s.color, &s.depth, &s.silhouette, &s.semantics,
                &s.final_T, &s.last_index, &s.tile_pairs, &s.pixel_box},
               blend_push, uint32_t(s.tiles_x), uint32_t(s.tiles_y));
    if (blend_push.last_window) break;
  }
  b.submit_and_wait();

  const int W = s.width, H = s.height;
  if (download_images) {
    download_image(s.color, out.color, W, H, 3);
    download_image(s.depth, out.depth, W, H, 1);
    download_image(s.silhouette, out.silhouette, W, H, 1);
    if (RD) download_image(s.semantics, out.semantics, W, H, RD);
    else out.semantics = ImageF();
    download_image(s.final_T, out.final_T, W, H, 1);
    out.last_index = ImageI32(W, H, 1);
    s.last_index.download(out.last_index.data.data(), 4 * pixels);
  }
  // The pair count is a statistic for callers of forward(); the device loops skip its read.
  std::vector<uint32_t> tile_pairs(download_images ? s.tiles : 0);
  if (download_images) s.tile_pairs.download(tile_pairs.data(), 4 * s.tiles);
  out.stats.blend_ms = ms_since(t0);

  out.stats.gaussians = N;
  out.stats.visible = visible;
  out.stats.intersections = K;
  out.stats.pairs = std::accumulate(tile_pairs.begin(), tile_pairs.end(), size_t(0));
}

}  // namespace hierslam::vk
