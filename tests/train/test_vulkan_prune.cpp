// Pruning on the device (shaders/prune_flags.comp, shaders/compact.comp, raster/vulkan/
// compaction.h): the resident map and Adam's moments compacted by the prune predicate give
// what GaussianMap::remove_if and optim::Adam::remove_if give on the host, survivors in order,
// for counts that are not multiples of a workgroup, NaN and inf parameters, nothing or
// everything removed. Skips without a Vulkan device.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "optim/adam.h"
#include "train/vulkan/device_adam.h"
#include "raster/vulkan/device_state.h"
#include "raster/vulkan_test_device.h"

namespace hierslam {
namespace {

constexpr float kMaxLogit = -5.3f, kMaxLogRadius = -1.6f;

// The predicate as the host map optimizer writes it.
std::vector<unsigned char> host_flags(const GaussianMap& m) {
  std::vector<unsigned char> f(m.size());
  for (size_t i = 0; i < m.size(); ++i)
    f[i] = m.opacity_logits()[i] < kMaxLogit || m.log_radii()[i] > kMaxLogRadius ||
           !std::isfinite(m.means()[3 * i]) || !std::isfinite(m.log_radii()[i]);
  return f;
}

GaussianMap random_map(size_t n, int D, double remove_share, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.f, 1.f);
  GaussianMap m(D);
  std::vector<float> emb(static_cast<size_t>(D));
  for (size_t i = 0; i < n; ++i) {
    float mean[3] = {u(rng), u(rng), u(rng)}, color[3] = {u(rng), u(rng), u(rng)};
    float logit = 2.f * u(rng), log_r = -3.f + u(rng);
    if (u(rng) < remove_share) {
      switch (i % 5) {
        case 0: logit = -6.f; break;
        case 1: log_r = -1.f; break;
        case 2: mean[0] = std::numeric_limits<float>::quiet_NaN(); break;
        case 3: log_r = std::numeric_limits<float>::infinity(); break;
        default: mean[0] = -std::numeric_limits<float>::infinity(); break;
      }
    }
    for (float& e : emb) e = u(rng);
    m.add(mean, log_r, color, logit, emb.data());
  }
  return m;
}

void expect_same_bits(const float* a, const float* b, size_t n, const char* what) {
  size_t bad = 0;
  for (size_t i = 0; i < n; ++i) bad += std::memcmp(&a[i], &b[i], 4) != 0;
  EXPECT_EQ(bad, 0u) << what;
}

}  // namespace

TEST(VulkanPrune, CompactsTheMapAndTheMomentsAsTheHost) {
  HS_REQUIRE_VULKAN(ctx);
  std::mt19937 rng(11);
  struct Case {
    size_t n;
    int D;
    double share;
  };
  for (const Case c : {Case{1, 0, 1.0}, Case{37, 3, 0.3}, Case{1000, 0, 0.0}, Case{4099, 5, 0.2},
                       Case{20011, 2, 0.6}, Case{300, 1, 1.0}}) {
    SCOPED_TRACE("n " + std::to_string(c.n) + ", D " + std::to_string(c.D));
    GaussianMap host = random_map(c.n, c.D, c.share, rng);
    auto dmap = std::make_shared<vk::DeviceMap>(ctx);
    dmap->sync(host);
    // A moment per mean value, the same on both sides.
    std::vector<float> m(3 * c.n), v(3 * c.n);
    for (size_t i = 0; i < m.size(); ++i) m[i] = float(i), v[i] = float(i) * 0.5f;
    optim::Adam host_adam;
    host_adam.restore(m, v, 3);
    vk::DeviceAdam dev_adam(ctx);
    dev_adam.restore(m, v, 3);

    vk::Compaction compaction(ctx);
    const uint32_t kept = compaction.select(dmap->means, dmap->log_radii, dmap->opacity_logits,
                                            uint32_t(c.n), kMaxLogit, kMaxLogRadius);
    const auto flags = host_flags(host);
    const size_t removed = host.remove_if(flags);
    host_adam.remove_if(flags, 3);
    ASSERT_EQ(size_t(kept), c.n - removed);
    vk::Batch b(ctx);
    compaction.record_map(b, *dmap);
    dev_adam.compact(b, compaction, 3);
    b.submit_and_wait();
    EXPECT_EQ(dmap->count(), host.size());
    EXPECT_EQ(dev_adam.size(), host_adam.size());

    GaussianMap back(c.D);
    dmap->download(back);
    ASSERT_EQ(back.size(), host.size());
    const size_t N = host.size();
    expect_same_bits(back.means(), host.means(), 3 * N, "means");
    expect_same_bits(back.log_radii(), host.log_radii(), N, "log_radii");
    expect_same_bits(back.colors(), host.colors(), 3 * N, "colors");
    expect_same_bits(back.opacity_logits(), host.opacity_logits(), N, "opacity_logits");
    expect_same_bits(back.semantics(), host.semantics(), size_t(c.D) * N, "semantics");
    expect_same_bits(dev_adam.first_moment().data(), host_adam.first_moment().data(), 3 * N, "first moment");
    expect_same_bits(dev_adam.second_moment().data(), host_adam.second_moment().data(), 3 * N, "second moment");
  }
}

}  // namespace hierslam
