// The semantic losses: values by hand, gradients wrt H, W and b against central finite
// differences (maths in double), float against double, thread-count independence, the schedule.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <cmath>
#include <random>

#include <omp.h>

#include "losses/finite_difference.h"
#include "semantics/semantic_loss_kernel.h"
#include "semantics/small_trees.h"

using namespace hierslam;
using hierslam::testing::numeric_gradient;
using hierslam::testing::random_semantics;
using hierslam::testing::small_tree;
using hierslam::testing::tree_path;

namespace {

// Random labels over the tree's classes, with some unknown ids (-1 and an unlisted id).
ImageI32 random_labels(const ClassTree& tree, int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  ImageI32 img(w, h, 1);
  for (int& v : img.data) {
    const unsigned r = rng() % (tree.num_classes() + 2);
    v = r < unsigned(tree.num_classes()) ? tree.classes()[r].id : (r % 2 ? -1 : 99999);
  }
  return img;
}

double loss_double(const ClassTree& tree, const LinearHead& head, const ImageF& sem, const ImageI32& labels,
                   SemanticLossWeights w, const ImageU8* mask = nullptr, ImageF* grad = nullptr,
                   LinearHead::Gradient* grad_head = nullptr) {
  return semantics_detail::semantic_loss_impl<double>(tree, head, sem, labels, w, {}, mask, grad, grad_head)
      .total;
}

// Central differences wrt the head's parameters, with the step float actually took.
std::vector<double> numeric_head_gradient(LinearHead head, const std::function<double(const LinearHead&)>& f,
                                          float h = 1e-3f) {
  std::vector<double> g(head.parameters().size());
  for (size_t i = 0; i < g.size(); ++i) {
    float& p = head.parameters()[i];
    const float original = p;
    p = original + h;
    const float plus = p;
    const double fp = f(head);
    p = original - h;
    const float minus = p;
    const double fm = f(head);
    p = original;
    g[i] = (fp - fm) / (double(plus) - double(minus));
  }
  return g;
}

}  // namespace

TEST(SemanticLoss, InterByHand) {
  const ClassTree t = small_tree();  // levels [2, 2]
  ImageF sem(2, 1, 4);
  // pixel 0, class 5 (code 0, 1): h = (1, 0 | 0, 2) -> log(1 + e^-1) + log(1 + e^-2)
  // pixel 1, class 0 (code 1, 0): h = (0, 0 | 0, 0) -> 2 log 2
  sem.data = {1, 0, 0, 2, 0, 0, 0, 0};
  ImageI32 labels(2, 1, 1);
  labels.data = {5, 0};
  ImageF grad;
  const LinearHead unused;
  const SemanticLossValue v = semantic_loss(t, unused, sem, labels, {1.0, 0.0}, {}, nullptr, &grad);
  const double p0 = std::log1p(std::exp(-1.0)) + std::log1p(std::exp(-2.0));
  const double p1 = 2 * std::log(2.0);
  EXPECT_EQ(v.pixels, 2u);
  EXPECT_NEAR(v.inter, (p0 + p1) / 2, 1e-6);
  EXPECT_NEAR(v.total, v.inter, 1e-12);
  EXPECT_EQ(v.cross, 0.0);
  // dL/dz = (softmax - onehot) / N per level: pixel 1 level 0 = (0.5, -0.5) / 2.
  EXPECT_NEAR(grad.at(1, 0, 0), 0.25, 1e-6);
  EXPECT_NEAR(grad.at(1, 0, 1), -0.25, 1e-6);
  const double s = 1 / (1 + std::exp(-1.0));  // softmax of slot 0 at pixel 0 level 0
  EXPECT_NEAR(grad.at(0, 0, 0), (s - 1) / 2, 1e-6);
  EXPECT_NEAR(grad.at(0, 0, 1), (1 - s) / 2, 1e-6);
}

TEST(SemanticLoss, CrossByHandAndIgnoredPixels) {
  const ClassTree t = small_tree();
  LinearHead head(4, 3, 1);
  std::fill(head.parameters().begin(), head.parameters().end(), 0.0f);
  head.parameters()[3 * 4 + 2] = 1.0f;  // b = (0, 0, 1): class index 2 (id 5) favoured
  ImageF sem(3, 1, 4, 0.0f);
  ImageI32 labels(3, 1, 1);
  labels.data = {5, 1234, 1};  // the unknown id is ignored
  const SemanticLossValue v = semantic_loss(t, head, sem, labels, {1.0, 5.0});
  EXPECT_EQ(v.pixels, 2u);
  EXPECT_NEAR(v.inter, 2 * std::log(2.0), 1e-6);
  const double lse = std::log(2 + std::exp(1.0));
  EXPECT_NEAR(v.cross, ((lse - 1) + lse) / 2, 1e-6);
  EXPECT_NEAR(v.total, v.inter + 5 * v.cross, 1e-9);

  // Unknown pixels, masked pixels and (with ignore_void) void pixels count for nothing.
  ImageF grad;
  ImageU8 mask(3, 1, 1, 1);
  mask.data[2] = 0;
  const SemanticLossValue m = semantic_loss(t, head, sem, labels, {1.0, 5.0}, {}, &mask, &grad);
  EXPECT_EQ(m.pixels, 1u);
  EXPECT_NEAR(m.cross, lse - 1, 1e-6);
  for (int c = 0; c < 4; ++c) {
    EXPECT_EQ(grad.at(1, 0, c), 0.0f);
    EXPECT_EQ(grad.at(2, 0, c), 0.0f);
  }
  labels.data = {0, 0, 1};
  SemanticLossOptions no_void;
  no_void.ignore_void = true;
  EXPECT_EQ(semantic_loss(t, head, sem, labels, {1.0, 0.0}, no_void).pixels, 1u);
  EXPECT_EQ(semantic_loss(t, head, sem, labels, {1.0, 0.0}).pixels, 3u);
  labels.data = {-1, -1, 7};
  ImageF g2;
  LinearHead::Gradient gh;
  const SemanticLossValue none = semantic_loss(t, head, sem, labels, {1.0, 5.0}, {}, nullptr, &g2, &gh);
  EXPECT_EQ(none.pixels, 0u);
  EXPECT_EQ(none.total, 0.0);
  for (float x : g2.data) EXPECT_EQ(x, 0.0f);
  for (float x : gh.weights) EXPECT_EQ(x, 0.0f);
}

TEST(SemanticLoss, RejectsShapes) {
  const ClassTree t = small_tree();
  const LinearHead head(4, 3);
  ImageI32 labels(2, 2, 1, 0);
  EXPECT_THROW(semantic_loss(t, head, ImageF(2, 2, 3), labels, {}), Error);
  EXPECT_THROW(semantic_loss(t, head, ImageF(2, 3, 4), labels, {}), Error);
  EXPECT_THROW(semantic_loss(t, LinearHead(4, 2), ImageF(2, 2, 4), labels, {1, 5}), Error);
  EXPECT_THROW(semantic_loss(ClassTree(), head, ImageF(2, 2, 4), labels, {}), Error);
  EXPECT_NO_THROW(semantic_loss(t, LinearHead(4, 2), ImageF(2, 2, 4), labels, {1, 0}));  // F unused
}

TEST(SemanticLoss, GradientsMatchFiniteDifferences) {
  const ClassTree tree = ClassTree::load(tree_path("scannet_nyu40"));  // D = 21, K = 41, 5 levels
  const LinearHead head(tree.dims(), tree.num_classes(), 7);
  const ImageF sem = random_semantics(3, 2, tree.dims(), 3);
  const ImageI32 labels = random_labels(tree, 3, 2, 4);
  ImageU8 mask(3, 2, 1, 1);
  mask.data[4] = 0;
  for (const SemanticLossWeights w : {SemanticLossWeights{1.0, 0.0}, SemanticLossWeights{0.0, 1.0},
                                      SemanticLossWeights{1.0, 5.0}}) {
    ImageF grad;
    LinearHead::Gradient grad_head;
    loss_double(tree, head, sem, labels, w, &mask, &grad, &grad_head);
    // wrt H
    const std::vector<double> num =
        numeric_gradient(sem, [&](const ImageF& x) { return loss_double(tree, head, x, labels, w, &mask); });
    EXPECT_LT(hierslam::testing::max_abs_difference(grad, num), 2e-6) << w.inter << " " << w.cross;
    EXPECT_GT(hierslam::testing::max_abs(num), 1e-3);
    // wrt W and b
    const std::vector<double> num_head = numeric_head_gradient(
        head, [&](const LinearHead& h) { return loss_double(tree, h, sem, labels, w, &mask); });
    const size_t nw = grad_head.weights.size();
    double worst = 0;
    for (size_t i = 0; i < num_head.size(); ++i) {
      const double a = i < nw ? grad_head.weights[i] : grad_head.bias[i - nw];
      worst = std::max(worst, std::abs(a - num_head[i]));
    }
    EXPECT_LT(worst, 2e-6) << w.inter << " " << w.cross;
    if (w.cross != 0) EXPECT_GT(hierslam::testing::max_abs(num_head), 1e-3);
  }
}

TEST(SemanticLoss, FloatMatchesDoubleAndThreadCount) {
  const ClassTree tree = ClassTree::load(tree_path("replica"));
  const LinearHead head(tree.dims(), tree.num_classes(), 2);
  // 2500 pixels: three chunks of the fixed-order sums.
  const ImageF sem = random_semantics(50, 50, tree.dims(), 5);
  const ImageI32 labels = random_labels(tree, 50, 50, 6);
  ImageF gd, gf1, gf2;
  LinearHead::Gradient hd, hf1, hf2;
  const double vd = loss_double(tree, head, sem, labels, {1, 5}, nullptr, &gd, &hd);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const SemanticLossValue v1 = semantic_loss(tree, head, sem, labels, {1, 5}, {}, nullptr, &gf1, &hf1);
  omp_set_num_threads(3);
  const SemanticLossValue v2 = semantic_loss(tree, head, sem, labels, {1, 5}, {}, nullptr, &gf2, &hf2);
  omp_set_num_threads(threads);
  EXPECT_NEAR(v1.total, vd, 1e-5 * vd);
  EXPECT_EQ(v1.total, v2.total);
  EXPECT_EQ(gf1.data, gf2.data);
  EXPECT_EQ(hf1.weights, hf2.weights);
  EXPECT_EQ(hf1.bias, hf2.bias);
  EXPECT_LT(hierslam::testing::max_abs_difference(gf1, std::vector<double>(gd.data.begin(), gd.data.end())), 1e-7);
  double worst = 0;
  for (size_t i = 0; i < hd.weights.size(); ++i) worst = std::max(worst, double(std::abs(hd.weights[i] - hf1.weights[i])));
  EXPECT_LT(worst, 1e-6);
}

TEST(SemanticSchedule, SwitchScalesWithIterations) {
  EXPECT_EQ(semantic_switch_iteration(60), 14);  // the reference
  EXPECT_EQ(semantic_switch_iteration(30), 7);
  EXPECT_EQ(semantic_switch_iteration(15), 4);  // 3.5 rounds up
  EXPECT_EQ(semantic_switch_iteration(10), 2);
  EXPECT_EQ(semantic_switch_iteration(2), 0);
  EXPECT_EQ(semantic_switch_iteration(1), 0);
  EXPECT_THROW(semantic_switch_iteration(0), Error);
  const SemanticLossWeights before = semantic_loss_weights(13, 60), after = semantic_loss_weights(14, 60);
  EXPECT_EQ(before.inter, 1.0);
  EXPECT_EQ(before.cross, 0.0);
  EXPECT_EQ(after.inter, 1.0);
  EXPECT_EQ(after.cross, 5.0);
  EXPECT_EQ(semantic_loss_weights(59, 60).cross, 5.0);
  EXPECT_EQ(semantic_loss_weights(0, 1).cross, 5.0);
}
