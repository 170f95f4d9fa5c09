// Every gradient of the hand-written backward pass against central finite differences of the
// forward pass, in double precision, per parameter type, per output channel and for the pose.
#include <gtest/gtest.h>

#include <hierslam/rasterizer.h>
#include <hierslam/se3.h>

#include "mixed_tile_sample.h"
#include "random_scene.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

enum class Channel { Color, Depth, Silhouette, Semantics, All };
const char* const kChannelNames[] = {"Color", "Depth", "Silhouette", "Semantics", "All"};
// How gtest (and so ctest's test list) prints a parameter: its name, not its bytes.
void PrintTo(Channel c, std::ostream* os) { *os << kChannelNames[int(c)]; }

struct LossWeights {
  cpu::GradImages<double> grad;
  Image<double> color, depth, silhouette, semantics;
};

// L = sum over pixels and channels of weight * output, so dL/d(output) = weight.
LossWeights make_weights(const RandomScene& s, Channel which, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const int W = s.cam.width, H = s.cam.height, D = s.semantic_dims;
  LossWeights w;
  const auto fill = [&](Image<double>& im, int channels) {
    im = Image<double>(W, H, channels);
    for (double& v : im.data) v = u(rng);
  };
  if (which == Channel::Color || which == Channel::All) fill(w.color, 3);
  if (which == Channel::Depth || which == Channel::All) fill(w.depth, 1);
  if (which == Channel::Silhouette || which == Channel::All) fill(w.silhouette, 1);
  if ((which == Channel::Semantics || which == Channel::All) && D) fill(w.semantics, D);
  w.grad = {&w.color, &w.depth, &w.silhouette, &w.semantics};
  return w;
}

double dot(const Image<double>& w, const Image<double>& out) {
  double sum = 0;
  if (w.empty()) return 0;
  for (size_t i = 0; i < w.data.size(); ++i) sum += w.data[i] * out.data[i];
  return sum;
}

// `semantic_pixels`: the pixels whose semantic channels are rendered (and so in the loss).
double loss(const RandomScene& s, const LossWeights& w, const raster::SemanticPixelSet& semantic_pixels = {}) {
  cpu::ForwardState<double> state;
  cpu::ForwardImages<double> im;
  cpu::render_forward(s.view(), s.cam, true, 1, state, im, semantic_pixels);
  return dot(w.color, im.color) + dot(w.depth, im.depth) + dot(w.silhouette, im.silhouette) +
         dot(w.semantics, im.semantics);
}

cpu::ParamGradients<double> analytic(const RandomScene& s, const LossWeights& w,
                                     const raster::SemanticPixelSet& semantic_pixels = {}) {
  cpu::ForwardState<double> state;
  cpu::ForwardImages<double> im;
  cpu::render_forward(s.view(), s.cam, true, 2, state, im, semantic_pixels);
  cpu::ParamGradients<double> g;
  cpu::render_backward(s.view(), s.cam, state, im.final_T, im.last_index, w.grad, g, 2);
  return g;
}

struct Check {
  int compared = 0, nonzero = 0, failed = 0;
  std::string first_failure;
};

void expect_close(Check& c, const std::string& what, double a, double fd) {
  ++c.compared;
  if (std::abs(a) > 1e-9) ++c.nonzero;
  const double tol = 1e-6 + 1e-5 * std::max(std::abs(a), std::abs(fd));
  if (std::abs(a - fd) > tol) {
    if (!c.failed) c.first_failure = what + ": analytic " + std::to_string(a) + " vs fd " + std::to_string(fd);
    ++c.failed;
  }
}

// Central difference of the loss in parameter `v[k]`.
double central_difference(RandomScene& s, std::vector<double>& v, size_t k, const LossWeights& w,
                          const raster::SemanticPixelSet& semantic_pixels) {
  const double eps = 1e-6, keep = v[k];
  v[k] = keep + eps;
  const double up = loss(s, w, semantic_pixels);
  v[k] = keep - eps;
  const double down = loss(s, w, semantic_pixels);
  v[k] = keep;
  return (up - down) / (2 * eps);
}

void check_parameters(RandomScene s, Channel ch, unsigned seed, const raster::SemanticPixelSet& semantic_pixels = {}) {
  const LossWeights w = make_weights(s, ch, seed);
  const auto g = analytic(s, w, semantic_pixels);
  struct Param { const char* name; std::vector<double>* values; const std::vector<double>* grad; };
  const Param params[] = {{"means", &s.means, &g.means},
                          {"log_radii", &s.log_radii, &g.log_radii},
                          {"colors", &s.colors, &g.colors},
                          {"opacity_logits", &s.opacity_logits, &g.opacity_logits},
                          {"semantics", &s.semantics, &g.semantics}};
  for (const Param& p : params) {
    Check c;
    for (size_t k = 0; k < p.values->size(); ++k)
      expect_close(c, std::string(p.name) + "[" + std::to_string(k) + "]", (*p.grad)[k],
                   central_difference(s, *p.values, k, w, semantic_pixels));
    EXPECT_EQ(c.failed, 0) << p.name << ": " << c.failed << " of " << c.compared << " differ; first "
                           << c.first_failure;
    // The test must exercise the parameter: colour gets no gradient from a depth-only loss, etc.
    const bool expect_signal =
        !(ch == Channel::Depth && (p.values == &s.colors || p.values == &s.semantics)) &&
        !(ch == Channel::Silhouette && (p.values == &s.colors || p.values == &s.semantics)) &&
        !(ch == Channel::Color && p.values == &s.semantics) &&
        !(ch == Channel::Semantics && p.values == &s.colors) && !p.values->empty();
    if (expect_signal) EXPECT_GT(c.nonzero, c.compared / 4) << p.name << " gradients mostly zero";
  }

  // Pose: L(exp(eps e_k) T_cw).
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) T(r, col) = s.cam.R[3 * r + col];
    T(r, 3) = s.cam.t[r];
  }
  const auto set_pose = [&](const Eigen::Matrix4d& P) {
    for (int r = 0; r < 3; ++r) {
      for (int col = 0; col < 3; ++col) s.cam.R[3 * r + col] = P(r, col);
      s.cam.t[r] = P(r, 3);
    }
  };
  Check c;
  for (int k = 0; k < 6; ++k) {
    Vec6 xi = Vec6::Zero();
    xi[k] = 1e-6;
    set_pose(se3_exp(xi) * T);
    const double up = loss(s, w, semantic_pixels);
    set_pose(se3_exp(-xi) * T);
    const double down = loss(s, w, semantic_pixels);
    set_pose(T);
    expect_close(c, "pose[" + std::to_string(k) + "]", g.pose[k], (up - down) / 2e-6);
  }
  EXPECT_EQ(c.failed, 0) << "pose: " << c.first_failure;
  EXPECT_GT(c.nonzero, 3);
}

}  // namespace

class CpuGradients : public ::testing::TestWithParam<Channel> {};

TEST_P(CpuGradients, MatchFiniteDifferences) {
  // Moderate sizes so that every Gaussian covers pixels; the nearly-opaque and tiny cases of
  // the random scenes are included.
  for (unsigned seed : {31u, 32u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomScene s = make_random_scene(seed, 40, 36, 28, 3);
    check_parameters(s, GetParam(), seed + 100);
  }
}

TEST(CpuGradients, SemanticsOnSampledPixelsMatchFiniteDifferences) {
  // RasterSettings::semantic_pixels: the semantic channels rendered on about half of the
  // tiles; the loss reads every channel, so its semantic part counts those pixels alone.
  for (unsigned seed : {33u, 34u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RandomScene s = make_random_scene(seed, 40, 36, 28, 3);
    const auto set = raster::SemanticPixelSet::of(hierslam::testing::mixed_tile_sample(36, 28, seed), 36, 28);
    check_parameters(s, Channel::Semantics, seed + 100, set);
    check_parameters(s, Channel::All, seed + 200, set);
  }
}

std::string channel_name(const ::testing::TestParamInfo<Channel>& info) { return kChannelNames[int(info.param)]; }

INSTANTIATE_TEST_SUITE_P(Channels, CpuGradients,
                         ::testing::Values(Channel::Color, Channel::Depth, Channel::Silhouette,
                                           Channel::Semantics, Channel::All),
                         channel_name);

namespace {

// The engine runs the float instantiation: it must agree with the double one checked above,
// in each instruction-set variant of the blends this processor runs, with the semantic
// channels on every pixel or (`sampled`) on about half of the tiles.
void expect_float_matches_double(unsigned seed, int D, bool sampled) {
  const RandomScene ds = make_random_scene(seed, 600, 80, 60, D);
  const FloatScene fs(ds);
  const auto set = raster::SemanticPixelSet::of(
      sampled ? hierslam::testing::mixed_tile_sample(80, 60, seed) : SemanticPixelSample{}, 80, 60);
  const LossWeights w = make_weights(ds, Channel::All, 7);
  const auto gd = analytic(ds, w, set);

  const auto to_float = [](const Image<double>& im) {
    Image<float> f(im.width, im.height, im.channels);
    for (size_t i = 0; i < im.data.size(); ++i) f.data[i] = float(im.data[i]);
    return f;
  };
  const Image<float> wc = to_float(w.color), wd = to_float(w.depth), ws = to_float(w.silhouette),
                     wh = to_float(w.semantics);
  const std::string chosen = hierslam::cpu_simd_variant();
  for (const std::string& variant : hierslam::cpu_simd_variants()) {
    SCOPED_TRACE(variant);
    hierslam::set_cpu_simd_variant(variant);
    cpu::ForwardState<float> state;
    cpu::ForwardImages<float> im;
    cpu::render_forward(fs.view(), fs.cam, true, 2, state, im, set);
    cpu::ParamGradients<float> gf;
    cpu::render_backward(fs.view(), fs.cam, state, im.final_T, im.last_index, {&wc, &wd, &ws, &wh}, gf, 2);

    const auto compare = [](const char* name, const std::vector<float>& f, const std::vector<double>& d) {
      double scale = 0;
      for (double v : d) scale = std::max(scale, std::abs(v));
      int bad = 0;
      for (size_t i = 0; i < d.size(); ++i)
        if (std::abs(f[i] - d[i]) > 2e-3 * scale + 1e-4 * std::abs(d[i])) ++bad;
      EXPECT_LE(bad, int(d.size() / 500)) << name;
    };
    compare("means", gf.means, gd.means);
    compare("log_radii", gf.log_radii, gd.log_radii);
    compare("colors", gf.colors, gd.colors);
    compare("opacity_logits", gf.opacity_logits, gd.opacity_logits);
    compare("semantics", gf.semantics, gd.semantics);
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(gf.pose[k], gd.pose[k], 1e-3 * (1 + std::abs(gd.pose[k])));
  }
  hierslam::set_cpu_simd_variant(chosen);
}

}  // namespace

TEST(CpuGradients, FloatPathMatchesDoubleInEveryCompiledVariant) { expect_float_matches_double(41, 4, false); }

TEST(CpuGradients, FloatPathMatchesDoubleOnSampledSemanticPixels) {
  // The sampled path of the float blends (the set's tiles blended with semantics, the others
  // without), with one and with two blocks of 16 channels.
  expect_float_matches_double(42, 4, true);
  expect_float_matches_double(43, 20, true);
}

TEST(CpuGradients, SemanticRecordsHoldTheSampledTilesSlotsAlone) {
  // The semantic record rows (pipeline.h BlendRecords): one per key slot of the set's tiles,
  // numbered in slot order, none for the other slots; on every pixel, row = slot.
  const FloatScene fs(make_random_scene(44, 600, 80, 60, 20));
  Image<float> wc(80, 60, 3, 0.5f), wd(80, 60, 1, -0.25f), ws(80, 60, 1, 0.125f), wh(80, 60, 20, 0.0625f);
  for (const bool sampled : {true, false}) {
    SCOPED_TRACE(sampled ? "sampled" : "every pixel");
    const auto set = raster::SemanticPixelSet::of(
        sampled ? hierslam::testing::mixed_tile_sample(80, 60, 44) : SemanticPixelSample{}, 80, 60);
    cpu::ForwardState<float> state;
    cpu::ForwardImages<float> im;
    cpu::render_forward(fs.view(), fs.cam, true, 2, state, im, set);
    cpu::ParamGradients<float> g;
    cpu::BlendRecords<float> records;
    cpu::render_backward(fs.view(), fs.cam, state, im.final_T, im.last_index, {&wc, &wd, &ws, &wh}, g, 2,
                         &records);
    const cpu::TileBins& bins = state.bins;
    const size_t K = bins.keys.size();
    ASSERT_EQ(records.semantic_dims, 20);
    ASSERT_EQ(records.semantic_row.size(), K);
    size_t in_set = 0;
    for (size_t k = 0; k < K; ++k) {
      const bool in = set.contains_tile(uint32_t(bins.keys[k] >> 32));
      in_set += in;
      EXPECT_EQ(records.semantic_row[bins.slots[k]] != cpu::kNoSemanticRow, in) << "key " << k;
    }
    if (sampled) EXPECT_LT(in_set, K);
    EXPECT_EQ(records.semantics.size(), in_set * 20);
    uint32_t next = 0;  // rows in slot order
    for (size_t slot = 0; slot < K; ++slot)
      if (records.semantic_row[slot] != cpu::kNoSemanticRow) EXPECT_EQ(records.semantic_row[slot], next++);
    // A Gaussian without a slot in the set has no semantic gradient.
    for (size_t i = 0; i < fs.view().count; ++i) {
      bool any_row = false;
      for (uint64_t slot = bins.offsets[i]; slot < bins.offsets[i + 1]; ++slot)
        any_row |= records.semantic_row[slot] != cpu::kNoSemanticRow;
      if (any_row) continue;
      for (int d = 0; d < 20; ++d) EXPECT_EQ(g.semantics[20 * i + d], 0.f);
    }
  }
}

TEST(CpuGradients, DeterministicAcrossThreads) {
  const FloatScene fs(make_random_scene(51, 3000, 120, 90, 2));
  Image<float> wc(120, 90, 3, 0.5f), wd(120, 90, 1, -0.25f);
  const auto run = [&](int threads) {
    cpu::ForwardState<float> state;
    cpu::ForwardImages<float> im;
    cpu::render_forward(fs.view(), fs.cam, true, threads, state, im);
    cpu::ParamGradients<float> g;
    cpu::render_backward(fs.view(), fs.cam, state, im.final_T, im.last_index,
                         {&wc, &wd, nullptr, nullptr}, g, threads);
    return g;
  };
  const auto a = run(2), b = run(2), c = run(1);
  EXPECT_EQ(a.means, b.means);
  EXPECT_EQ(a.means, c.means);  // per-slot records summed in slot order: thread-independent
  EXPECT_EQ(a.log_radii, c.log_radii);
  EXPECT_EQ(a.opacity_logits, c.opacity_logits);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(a.pose[k], c.pose[k]);
}

TEST(CpuGradients, UnrenderedSemanticsCostNothingAndChangeNothing) {
  // Tracking renders no semantic channels: the gradients of a semantic map must then be those
  // of the same map without embeddings, with no semantic gradient at all.
  const FloatScene with(make_random_scene(61, 2000, 96, 72, 6));
  cpu::GaussianView<float> plain = with.view();
  plain.semantic_dims = 0, plain.semantics = nullptr;
  Image<float> wc(96, 72, 3, 0.5f), wd(96, 72, 1, -0.25f), ws(96, 72, 1, 0.125f);
  const auto run = [&](const cpu::GaussianView<float>& v) {
    cpu::ForwardState<float> state;
    cpu::ForwardImages<float> im;
    cpu::render_forward(v, with.cam, false, 2, state, im);
    cpu::ParamGradients<float> g;
    cpu::BlendRecords<float> records;
    cpu::render_backward(v, with.cam, state, im.final_T, im.last_index, {&wc, &wd, &ws, nullptr}, g, 2,
                         &records);
    EXPECT_EQ(records.fixed.size(), state.bins.keys.size() * size_t(cpu::kRecordFixed));
    EXPECT_EQ(records.semantic_dims, 0);
    EXPECT_TRUE(records.semantics.empty());
    return g;
  };
  const auto a = run(with.view()), b = run(plain);
  EXPECT_TRUE(a.semantics.empty());
  EXPECT_EQ(a.means, b.means);
  EXPECT_EQ(a.log_radii, b.log_radii);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.opacity_logits, b.opacity_logits);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(a.pose[k], b.pose[k]);
}
