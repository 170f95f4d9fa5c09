// The resident map: chunked diff against a host shadow, upload of the chunks that differ.
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include <hierslam/error.h>

#include "raster/vulkan/device_state.h"

namespace hierslam::vk {

DeviceMap::DeviceMap(std::shared_ptr<Context> ctx)
    : means(ctx, "map.means"),
      log_radii(ctx, "map.log_radii"),
      colors(ctx, "map.colors"),
      opacity_logits(ctx, "map.opacity_logits"),
      semantics(ctx, "map.semantics") {}

void DeviceMap::invalidate(int which) { shadows_.at(size_t(which)).valid = false; }

size_t DeviceMap::sync_buffer(Buffer& buffer, Shadow& shadow, const float* data, size_t floats) {
  const size_t bytes = floats * sizeof(float);
  // Growing keeps the contents the shadow describes (the prefix both have).
  const size_t keep = shadow.valid ? std::min(shadow.bytes.size(), bytes) : 0;
  buffer.ensure_keep(bytes, keep);
  if (!shadow.valid) {
    shadow.bytes.clear();
    shadow.valid = true;
  }
  const auto* src = reinterpret_cast<const unsigned char*>(data);
  size_t sent = 0;
  const size_t known = std::min(shadow.bytes.size(), bytes);
  shadow.bytes.resize(bytes);
  // Which chunks differ, then runs of differing chunks go up as one upload each. (Serial: an
  // OpenMP loop here was 5x slower on this loaded 2-core machine, each region waiting for a
  // descheduled thread.)
  const size_t chunks = (bytes + kChunkBytes - 1) / kChunkBytes;
  std::vector<unsigned char> differs(chunks);
  for (long long c = 0; c < static_cast<long long>(chunks); ++c) {
    const size_t at = size_t(c) * kChunkBytes, n = std::min(kChunkBytes, bytes - at);
    differs[size_t(c)] = !(at + n <= known && std::memcmp(shadow.bytes.data() + at, src + at, n) == 0);
  }
  for (size_t c = 0; c < chunks;) {
    if (!differs[c]) {
      ++c;
      continue;
    }
    size_t e = c;
    while (e < chunks && differs[e]) ++e;
    const size_t at = c * kChunkBytes, n = std::min(e * kChunkBytes, bytes) - at;
    buffer.upload(src + at, n, at);
    std::memcpy(shadow.bytes.data() + at, src + at, n);
    sent += n;
    c = e;
  }
  return sent;
}

void DeviceMap::sync(const GaussianMap& map) {
  const size_t N = map.size();
  const int D = map.semantic_dims();
  if (D != semantic_dims_) shadows_[4].valid = false;
  count_ = N;
  semantic_dims_ = D;
  size_t sent = 0;
  sent += sync_buffer(means, shadows_[0], map.means(), 3 * N);
  sent += sync_buffer(log_radii, shadows_[1], map.log_radii(), N);
  sent += sync_buffer(colors, shadows_[2], map.colors(), 3 * N);
  sent += sync_buffer(opacity_logits, shadows_[3], map.opacity_logits(), N);
  sent += sync_buffer(semantics, shadows_[4], map.semantics(), size_t(D) * N);
  last_upload_ = sent;
  total_upload_ += sent;
}

void DeviceMap::download(GaussianMap& map) {
  const size_t N = count_;
  const int D = semantic_dims_;
  if (map.semantic_dims() != D)
    throw Error("vulkan map download: the map has " + std::to_string(map.semantic_dims()) +
                " semantic dims, the device copy " + std::to_string(D));
  map.resize(N);
  Buffer* buffers[5] = {&means, &log_radii, &colors, &opacity_logits, &semantics};
  float* dst[5] = {map.means(), map.log_radii(), map.colors(), map.opacity_logits(), map.semantics()};
  const size_t floats[5] = {3 * N, N, 3 * N, N, size_t(D) * N};
  for (int k = 0; k < 5; ++k) {
    const size_t bytes = floats[k] * sizeof(float);
    if (bytes) buffers[k]->download(dst[k], bytes);
    Shadow& sh = shadows_[size_t(k)];
    sh.bytes.assign(reinterpret_cast<const unsigned char*>(dst[k]),
                    reinterpret_cast<const unsigned char*>(dst[k]) + bytes);
    sh.valid = true;
  }
}

void DeviceMap::set_count(size_t count) {
  count_ = count;
  for (Shadow& sh : shadows_) sh.valid = false;
}

VulkanState::VulkanState(std::shared_ptr<Context> c, std::shared_ptr<DeviceMap> m)
    : ctx(c),
      map(std::move(m)),
      p_cam(c, "p_cam"),
      mean2d(c, "mean2d"),
      cov2d(c, "cov2d"),
      conic(c, "conic"),
      opacity(c, "opacity"),
      pixel_box(c, "pixel_box"),
      tiles_touched(c, "tiles_touched"),
      offsets(c, "offsets"),
      slot_owner(c, "slot_owner"),
      keys(c, "keys"),
      slots(c, "slots"),
      tile_ranges(c, "tile_ranges"),
      color(c, "color", Buffer::Kind::Readback),
      depth(c, "depth", Buffer::Kind::Readback),
      silhouette(c, "silhouette", Buffer::Kind::Readback),
      semantics(c, "semantics", Buffer::Kind::Readback),
      final_T(c, "final_T", Buffer::Kind::Readback),
      last_index(c, "last_index", Buffer::Kind::Readback),
      tile_pairs(c, "tile_pairs", Buffer::Kind::Readback),
      counters(c, "counters") {}

}  // namespace hierslam::vk
