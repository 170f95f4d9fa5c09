// Prediction: top-down decoding restricted to children, per-level and final labels, per-level
// mIoU with eval's frame_miou, the palette; and a small fit of H and F that recovers the labels.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/evaluation.h>
#include <hierslam/semantics.h>

#include <limits>
#include <random>
#include <string>

#include "semantics/small_trees.h"

using namespace hierslam;
using hierslam::testing::small_tree;
using hierslam::testing::tree_path;

namespace {

// levels [2, 3]: "p" has children p0, p1, p2; "q" has one child q0.
ClassTree uneven_tree() {
  return ClassTree::build({{10, "p", 0, -1, 0}, {11, "q", 0, -1, 1}, {20, "p0", 1, 10, 0}, {21, "p1", 1, 10, 1},
                           {22, "p2", 1, 10, 2}, {23, "q0", 1, 11, 0}},
                          {{0, "void", 23}, {1, "a", 20}, {2, "b", 21}, {3, "c", 22}});
}

ImageF encode_image(const ClassTree& tree, const ImageI32& labels) {
  ImageF sem(labels.width, labels.height, tree.dims());
  for (size_t p = 0; p < labels.pixels(); ++p) {
    const std::vector<float> h = tree.encode(labels.data[p]);
    std::copy(h.begin(), h.end(), sem.data.begin() + p * tree.dims());
  }
  return sem;
}

}  // namespace

TEST(Decode, GreedyIsRestrictedToTheChosenNodesChildren) {
  const ClassTree t = uneven_tree();
  EXPECT_EQ(t.levels(), (std::vector<int>{2, 3}));
  int nodes[2];
  // Level 0 picks q; a plain argmax of level 1 would pick slot 2, which q does not have.
  const float h1[5] = {0.0f, 1.0f, 0.0f, 0.0f, 5.0f};
  t.decode(h1, nodes, TreeDecoder::Greedy);
  EXPECT_EQ(nodes[0], 11);
  EXPECT_EQ(nodes[1], 23);
  // Level 0 picks p; slot 1 wins among p's children.
  const float h2[5] = {2.0f, 1.0f, 0.0f, 3.0f, 1.0f};
  t.decode(h2, nodes, TreeDecoder::Greedy);
  EXPECT_EQ(nodes[0], 10);
  EXPECT_EQ(nodes[1], 21);
  // Ties keep the lower index.
  const float h3[5] = {1.0f, 1.0f, 0.5f, 0.5f, 0.5f};
  t.decode(h3, nodes, TreeDecoder::Greedy);
  EXPECT_EQ(nodes[0], 10);
  EXPECT_EQ(nodes[1], 20);
}

// The hand-made embedding where the two decoders differ: greedy takes q at level 0 (1 > 0) and
// is left with q0 (slot 0: 0); the path p -> p2 scores 0 + 5 against q -> q0's 1 + 0.
TEST(Decode, PathTakesTheBestWholePathWhereGreedyDoesNot) {
  const ClassTree t = uneven_tree();
  int greedy[2], path[2];
  const float h[5] = {0.0f, 1.0f, 0.0f, 0.0f, 5.0f};
  t.decode(h, greedy, TreeDecoder::Greedy);
  t.decode(h, path, TreeDecoder::Path);
  EXPECT_EQ(greedy[0], 11);
  EXPECT_EQ(greedy[1], 23);
  EXPECT_EQ(path[0], 10);
  EXPECT_EQ(path[1], 22);
  int by_default[2];
  t.decode(h, by_default);
  EXPECT_EQ(by_default[1], 22) << "the path decoder is the default";
  // Where the best path starts at the best top node, both agree; ties keep the lower index.
  const float h2[5] = {2.0f, 1.0f, 0.0f, 3.0f, 1.0f};
  t.decode(h2, path);
  EXPECT_EQ(path[0], 10);
  EXPECT_EQ(path[1], 21);
  const float h3[5] = {1.0f, 1.0f, 0.5f, 0.5f, 0.5f};
  t.decode(h3, path);
  EXPECT_EQ(path[0], 10);
  EXPECT_EQ(path[1], 20);
  // NaN never wins: p's slot is NaN, so q -> q0 is the only scored path, though p2's slot is
  // the largest.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float h4[5] = {nan, 0.0f, 1.0f, 1.0f, 7.0f};
  t.decode(h4, path);
  EXPECT_EQ(path[0], 11);
  EXPECT_EQ(path[1], 23);
}

// On the Replica tree (6 levels, 102 classes) and random embeddings, the path decoder returns
// the class whose path has the largest sum of slot values, found by trying every class, and
// never a path that scores below greedy's.
TEST(Decode, PathIsTheBestOfEveryClassPath) {
  const ClassTree tree = ClassTree::load(tree_path("replica"));
  const int L = tree.num_levels(), D = tree.dims(), K = tree.num_classes();
  std::mt19937 rng(5);
  std::normal_distribution<float> value(0.f, 1.f);
  const auto path_score = [&](const std::vector<float>& h, const std::vector<int>& nodes) {
    double s = 0;
    for (int l = 0; l < L; ++l) s += h[size_t(tree.level_offset(l) + tree.node(nodes[size_t(l)]).index)];
    return s;
  };
  int greedy_worse = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<float> h(static_cast<size_t>(D));
    for (float& v : h) v = value(rng);
    double best = -1e30;
    int best_k = -1;
    for (int k = 0; k < K; ++k) {
      const double s = path_score(h, tree.class_path(k));
      if (s > best) best = s, best_k = k;
    }
    std::vector<int> path(static_cast<size_t>(L)), greedy(static_cast<size_t>(L));
    tree.decode(h.data(), path.data(), TreeDecoder::Path);
    tree.decode(h.data(), greedy.data(), TreeDecoder::Greedy);
    ASSERT_EQ(path, tree.class_path(best_k)) << "trial " << trial;
    EXPECT_GE(path_score(h, path), path_score(h, greedy)) << "trial " << trial;
    greedy_worse += path_score(h, greedy) < best;
  }
  EXPECT_GT(greedy_worse, 0) << "the embeddings never separate the decoders: the test tests nothing";
}

TEST(Decode, DecoderNames) {
  EXPECT_EQ(tree_decoder("path"), TreeDecoder::Path);
  EXPECT_EQ(tree_decoder("greedy"), TreeDecoder::Greedy);
  EXPECT_STREQ(tree_decoder_name(TreeDecoder::Greedy), "greedy");
  try {
    tree_decoder("viterbi");
    ADD_FAILURE() << "an unknown decoder was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'viterbi' (choose path, path_head or greedy)"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(tree_decoder("path_head"), TreeDecoder::PathWithHead);
}

// With a score per class at the leaves (F's logits for path_head), the decoder returns the
// class maximising its path's sum plus its score, found by trying every class; large scores
// take over, and the plain decode refuses path_head (it has no F).
TEST(Decode, PathWithClassScoresIsTheBestOfEveryClass) {
  const ClassTree tree = ClassTree::load(tree_path("replica"));
  const int L = tree.num_levels(), D = tree.dims(), K = tree.num_classes();
  std::mt19937 rng(9);
  std::normal_distribution<float> value(0.f, 1.f);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<float> h(static_cast<size_t>(D)), scores(static_cast<size_t>(K));
    for (float& v : h) v = value(rng);
    for (float& v : scores) v = (trial % 2 ? 10.f : 1.f) * value(rng);
    double best = -1e30;
    int best_k = -1;
    for (int k = 0; k < K; ++k) {
      const std::vector<int> path = tree.class_path(k);
      double s = scores[static_cast<size_t>(k)];
      for (int l = 0; l < L; ++l) s += h[static_cast<size_t>(tree.level_offset(l) + tree.node(path[size_t(l)]).index)];
      if (s > best) best = s, best_k = k;
    }
    std::vector<int> nodes(static_cast<size_t>(L));
    tree.decode_path(h.data(), scores.data(), nodes.data());
    ASSERT_EQ(nodes, tree.class_path(best_k)) << "trial " << trial;
  }
  std::vector<float> h(static_cast<size_t>(D), 0.f);
  std::vector<int> nodes(static_cast<size_t>(L));
  EXPECT_THROW(tree.decode(h.data(), nodes.data(), TreeDecoder::PathWithHead), Error);
  EXPECT_THROW(predict_levels(tree, ImageF(2, 2, D), TreeDecoder::PathWithHead), Error);

  // predict_levels with F: per pixel, decode_path with F's logits (LinearHead::apply).
  const LinearHead head(D, K, 4);
  ImageF sem(5, 3, D);
  for (float& v : sem.data) v = value(rng);
  const std::vector<ImageI32> levels = predict_levels(tree, sem, TreeDecoder::PathWithHead, &head);
  std::vector<float> logits(static_cast<size_t>(K));
  for (size_t p = 0; p < sem.pixels(); ++p) {
    head.apply(sem.data.data() + p * size_t(D), logits.data());
    tree.decode_path(sem.data.data() + p * size_t(D), logits.data(), nodes.data());
    for (int l = 0; l < L; ++l) EXPECT_EQ(levels[size_t(l)].data[p], nodes[size_t(l)]) << "pixel " << p << " level " << l;
  }
  const LinearHead other(D, K + 1);
  EXPECT_THROW(predict_levels(tree, sem, TreeDecoder::PathWithHead, &other), Error);
}

TEST(Predict, LevelsAndLeafClassesOfEncodedLabels) {
  const ClassTree tree = ClassTree::load(tree_path("replica"));
  ImageI32 labels(12, 9, 1);
  for (size_t p = 0; p < labels.pixels(); ++p) labels.data[p] = tree.classes()[(p * 7) % tree.num_classes()].id;
  const ImageF sem = encode_image(tree, labels);
  const std::vector<ImageI32> levels = predict_levels(tree, sem);
  ASSERT_EQ(static_cast<int>(levels.size()), tree.num_levels());
  for (int l = 0; l < tree.num_levels(); ++l) {
    EXPECT_EQ(levels[l].data, tree.level_labels(labels, l).data) << "level " << l;
    EXPECT_DOUBLE_EQ(frame_miou(tree.level_labels(labels, l), levels[l]), 1.0);
  }
  EXPECT_EQ(predict_leaf_classes(tree, sem).data, labels.data);
  EXPECT_THROW(predict_levels(tree, ImageF(2, 2, 5)), Error);
}

TEST(Predict, PerLevelMiouSeesWhereAMistakeIs) {
  // One pixel predicted as a sibling leaf: level 0 is still right, level 1 is not.
  const ClassTree t = small_tree();
  ImageI32 gt(4, 1, 1);
  gt.data = {1, 1, 5, 0};
  ImageI32 pred = gt;
  pred.data[1] = 5;  // x -> y: both under "a"
  const std::vector<ImageI32> levels = predict_levels(t, encode_image(t, pred));
  EXPECT_DOUBLE_EQ(frame_miou(t.level_labels(gt, 0), levels[0]), 1.0);
  // Level 1: a1 IoU 1/2, a2 IoU 1/2, b1 IoU 1.
  EXPECT_NEAR(frame_miou(t.level_labels(gt, 1), levels[1]), 2.0 / 3.0, 1e-12);
}

TEST(Predict, ClassesAreTheArgmaxOfF) {
  const ClassTree flat = ClassTree::flat({{0, "void"}, {4, "a"}, {9, "b"}});
  LinearHead f(3, 3);
  f.parameters() = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};  // identity, no bias
  ImageF sem(2, 1, 3);
  sem.data = {0.1f, 0.7f, 0.2f, 0.0f, 0.0f, 3.0f};
  EXPECT_EQ(predict_classes(flat, f, sem).data, (std::vector<int>{4, 9}));
  EXPECT_EQ(predict_leaf_classes(flat, sem).data, (std::vector<int>{4, 9}));
  f.parameters()[9] = 10.0f;  // bias of class index 0
  EXPECT_EQ(predict_classes(flat, f, sem).data, (std::vector<int>{0, 0}));
  EXPECT_THROW(predict_classes(flat, LinearHead(3, 2), sem), Error);
}

TEST(Palette, DeterministicAndDistinct) {
  float a[3], b[3], c[3];
  palette_color(17, a);
  palette_color(17, b);
  palette_color(18, c);
  EXPECT_EQ(std::vector<float>(a, a + 3), std::vector<float>(b, b + 3));
  EXPECT_GT(std::abs(a[0] - c[0]) + std::abs(a[1] - c[1]) + std::abs(a[2] - c[2]), 0.2f);
  for (int id = 0; id < 3000; ++id) {
    palette_color(id, a);
    for (float v : a) {
      EXPECT_GE(v, 0.0f);
      EXPECT_LE(v, 1.0f);
    }
    EXPECT_GT(a[0] + a[1] + a[2], 0.1f) << id;  // never black, which marks void / no label
  }
  ImageI32 ids(3, 1, 1);
  ids.data = {-1, 0, 5};
  const ImageF rgb = colorize(ids, true), rgb_void = colorize(ids, false);
  EXPECT_EQ(rgb.channels, 3);
  for (int c2 = 0; c2 < 3; ++c2) {
    EXPECT_EQ(rgb.at(0, 0, c2), 0.0f);
    EXPECT_EQ(rgb.at(1, 0, c2), 0.0f);
  }
  palette_color(0, a);
  palette_color(5, b);
  EXPECT_EQ(rgb_void.at(1, 0, 0), a[0]);
  EXPECT_EQ(rgb.at(2, 0, 1), b[1]);
}

TEST(Predict, FittingHAndFRecoversTheLabels) {
  // Gradient descent on the rendered image itself (standing in for the Gaussians) with the
  // trainer's losses and F's Adam: every level and F's labels end up right.
  const ClassTree tree = ClassTree::load(tree_path("scannet_nyu40"));
  SemanticTrainer::Settings s;
  s.mapping_iterations = 30;
  s.head_learning_rate = 0.05;  // F has few steps here
  SemanticTrainer trainer(tree, s);
  ImageI32 labels(8, 6, 1);
  std::mt19937 rng(1);
  for (int& v : labels.data) v = tree.classes()[rng() % tree.num_classes()].id;
  ImageF sem(8, 6, tree.dims());
  for (float& v : sem.data) v = float(rng() % 1000) / 1000.0f;  // as new Gaussians: U[0, 1)
  ImageF grad;
  double first = 0, last = 0;
  for (int step = 0; step < 8; ++step)
    for (int it = 0; it < s.mapping_iterations; ++it) {
      const SemanticLossValue v = trainer.mapping_iteration(it, sem, labels, 1.0, &grad);
      if (step == 0 && it == 0) first = v.total;
      last = v.total;
      for (size_t i = 0; i < sem.data.size(); ++i) sem.data[i] -= 20.0f * grad.data[i];
    }
  EXPECT_LT(last, 0.1 * first);
  const std::vector<ImageI32> levels = predict_levels(tree, sem);
  for (int l = 0; l < tree.num_levels(); ++l)
    EXPECT_DOUBLE_EQ(frame_miou(tree.level_labels(labels, l), levels[l]), 1.0) << "level " << l;
  EXPECT_DOUBLE_EQ(frame_miou(labels, predict_classes(tree, trainer.head(), sem)), 1.0);
}
