// mapping.semantic_pixels: the random pixel sets (about the asked count, fresh each iteration,
// the same for the same seed), and the sampled semantic term: its loss and gradient are the
// masked loss on that set (zero gradient elsewhere), and that gradient against central finite
// differences of the sampled loss.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <cmath>
#include <random>

#include "losses/finite_difference.h"
#include "raster/mixed_tile_sample.h"
#include "semantics/semantic_loss_kernel.h"
#include "semantics/small_trees.h"
#include "train/semantic_term.h"

using namespace hierslam;
using hierslam::testing::numeric_gradient;
using hierslam::testing::random_semantics;
using hierslam::testing::small_tree;

namespace {

size_t ones(const ImageU8& m) {
  size_t n = 0;
  for (unsigned char v : m.data) n += v != 0;
  return n;
}

ImageI32 random_labels(const ClassTree& tree, int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  ImageI32 img(w, h, 1);
  for (int& v : img.data) v = tree.classes()[rng() % tree.num_classes()].id;
  return img;
}

}  // namespace

TEST(SemanticPixels, SetsHaveAboutTheCountAndChangeEachIteration) {
  const int W = 640, H = 480, n = W * H / 10;  // 10 % of 40 x 30 tiles of 16 x 16 pixels
  const ImageU8 a = train::sampled_pixel_mask(W, H, n, 42, 0);
  const ImageU8 b = train::sampled_pixel_mask(W, H, n, 42, 1);
  const ImageU8 c = train::sampled_pixel_mask(W, H, n, 43, 0);
  // Whole tiles, Binomial(1200, 0.1): standard deviation 10.4 tiles (2660 pixels); 5 sigma.
  for (const ImageU8* m : {&a, &b, &c}) {
    EXPECT_NEAR(double(ones(*m)), double(n), 13300.0);
  }
  EXPECT_EQ(train::sampled_pixel_mask(W, H, n, 42, 0).data, a.data);  // a function of its inputs
  // The rasterizer's set, pixel for pixel (a view whose last tile column and row are partial).
  const ImageU8 odd = train::sampled_pixel_mask(W - 9, H - 5, n, 42, 0);
  const auto set = raster::SemanticPixelSet::of({n, 42, 0}, W - 9, H - 5);
  for (int y = 0; y < H - 5; ++y)
    for (int x = 0; x < W - 9; ++x) ASSERT_EQ(odd.at(x, y) != 0, set.contains(uint32_t(y * (W - 9) + x))) << x << "," << y;
  size_t both = 0;
  for (size_t p = 0; p < a.data.size(); ++p) both += a.data[p] && b.data[p];
  // Independent sets overlap in about 10 % of n = 3070 pixels; the same set would in n.
  EXPECT_LT(both, 9000u);
  EXPECT_NE(a.data, c.data);
  // Spread over the image: every 160-row band (400 tiles) holds about a third of the set.
  for (int band = 0; band < 3; ++band) {
    size_t k = 0;
    for (int y = band * 160; y < band * 160 + 160; ++y)
      for (int x = 0; x < W; ++x) k += a.at(x, y) != 0;
    EXPECT_NEAR(double(k), n / 3.0, 8000.0);  // 5 sigma of Binomial(400, 0.1) tiles
  }
  // 0 and a count that covers the view take every pixel.
  EXPECT_EQ(ones(train::sampled_pixel_mask(W, H, 0, 42, 0)), size_t(W * H));
  EXPECT_EQ(ones(train::sampled_pixel_mask(W, H, W * H, 42, 0)), size_t(W * H));
}

TEST(SemanticPixels, SampledTermIsTheMaskedLossWithItsGradient) {
  const ClassTree tree = small_tree();
  const int W = 40, H = 20, D = tree.dims();  // 3 x 2 tiles, the last column and row partial
  const ImageF sem = random_semantics(W, H, D, 3);
  const ImageI32 labels = random_labels(tree, W, H, 4);
  SemanticTrainer::Settings settings;
  settings.mapping_iterations = 100;
  // About half of the tiles, in the schedule's first part (the inter-level loss only, F untouched).
  const SemanticPixelSample mixed = hierslam::testing::mixed_tile_sample(W, H, 7);
  const int pixels = mixed.pixels, iteration = mixed.iteration;
  const uint64_t seed = mixed.seed;
  ASSERT_LT(iteration, semantic_switch_iteration(settings.mapping_iterations));
  const ImageU8 mask = train::sampled_pixel_mask(W, H, pixels, seed, iteration);
  ASSERT_GT(ones(mask), 0u);
  ASSERT_LT(ones(mask), size_t(W * H));

  SemanticTrainer sampled_trainer(tree, settings), masked_trainer(tree, settings);
  const std::vector<const ImageI32*> views = {&labels};
  train::HierarchicalSemanticTerm term(sampled_trainer, views, 0.5, pixels, seed);
  // The device loops compute it from the tree form, drawing the same set (pixel_sample).
  EXPECT_EQ(term.tree_form(), &term);
  const SemanticPixelSample sample = term.pixel_sample(iteration);
  EXPECT_EQ(sample.pixels, pixels);
  EXPECT_EQ(sample.seed, seed);
  EXPECT_EQ(sample.iteration, iteration);
  ImageF grad;
  const double loss = term.host_loss(iteration, 0, sem, &grad);
  ImageF grad_masked;
  const double masked = masked_trainer.mapping_iteration(iteration, sem, labels, 0.5, &grad_masked, &mask).total;
  EXPECT_EQ(loss, masked);
  EXPECT_EQ(grad.data, grad_masked.data);
  for (int p = 0; p < W * H; ++p)
    if (!mask.data[size_t(p)])
      for (int d = 0; d < D; ++d) ASSERT_EQ(grad.data[size_t(p) * D + d], 0.f) << "pixel " << p;

  // The sampled loss's gradient against central finite differences (the kernel in double,
  // the weights of that iteration).
  const SemanticLossWeights w = masked_trainer.iteration_weights(iteration, 0.5);
  ASSERT_EQ(w.cross, 0.0);
  ImageF grad_double;
  semantics_detail::semantic_loss_impl<double>(tree, masked_trainer.head(), sem, labels, w, {}, &mask,
                                               &grad_double, nullptr);
  const std::vector<double> numeric = numeric_gradient(sem, [&](const ImageF& x) {
    return semantics_detail::semantic_loss_impl<double>(tree, masked_trainer.head(), x, labels, w, {}, &mask,
                                                        nullptr, nullptr)
        .total;
  });
  for (size_t i = 0; i < numeric.size(); ++i) {
    EXPECT_NEAR(grad_double.data[i], numeric[i], 1e-6) << i;
    EXPECT_NEAR(grad.data[i], grad_double.data[i], 1e-5) << i;
  }
}

TEST(SemanticPixels, NegativeCountIsAnError) {
  const ClassTree tree = small_tree();
  SemanticTrainer trainer(tree, {});
  const std::vector<const ImageI32*> views;
  EXPECT_THROW(train::HierarchicalSemanticTerm(trainer, views, 0.5, -1, 0), Error);
}
