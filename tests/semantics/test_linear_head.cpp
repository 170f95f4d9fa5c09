// F: initialisation, apply, Adam steps, optimizer state save/restore; the trainer's schedule.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <cmath>

#include "semantics/small_trees.h"

using namespace hierslam;
using hierslam::testing::small_tree;

TEST(LinearHead, InitialisationIsSeededAndBounded) {
  const LinearHead a(16, 5, 3), b(16, 5, 3), c(16, 5, 4);
  EXPECT_EQ(a.parameters().size(), 16u * 5 + 5);
  EXPECT_EQ(a.state_bytes(), 3 * sizeof(float) * (16 * 5 + 5));  // parameters and two Adam moments
  EXPECT_EQ(a.parameters(), b.parameters());
  EXPECT_NE(a.parameters(), c.parameters());
  for (float p : a.parameters()) EXPECT_LE(std::abs(p), 0.25f);  // 1 / sqrt(16)
  EXPECT_THROW(LinearHead(0, 3), Error);
  EXPECT_DOUBLE_EQ(a.learning_rate(), 5e-4);
}

TEST(LinearHead, ApplyIsWhPlusB) {
  LinearHead f(2, 3);
  f.parameters() = {1, 2, 3, 4, 5, 6, 0.5f, -1, 0};  // W rows (1 2) (3 4) (5 6), b
  const float h[2] = {1, -1};
  float z[3];
  f.apply(h, z);
  EXPECT_FLOAT_EQ(z[0], -0.5f);
  EXPECT_FLOAT_EQ(z[1], -2.0f);
  EXPECT_FLOAT_EQ(z[2], -1.0f);
}

TEST(LinearHead, AdamStepAndStateRoundTrip) {
  LinearHead a(3, 2, 1);
  const std::vector<float> start = a.parameters();
  LinearHead::Gradient g{{0.1f, -0.2f, 0.3f, 0.0f, 1.0f, -1.0f}, {0.5f, -0.5f}};
  a.adam_step(g);
  // First step: m_hat / sqrt(v_hat) = sign(g), so each parameter moves by lr against its gradient.
  EXPECT_NEAR(a.parameters()[0], start[0] - 5e-4, 1e-7);
  EXPECT_NEAR(a.parameters()[1], start[1] + 5e-4, 1e-7);
  EXPECT_EQ(a.parameters()[3], start[3]);  // zero gradient
  a.adam_step(g);
  EXPECT_EQ(a.optimizer_state().steps, 2);

  // Save, restore into a head with the same parameters, continue: bit for bit the same.
  LinearHead b(3, 2, 99);
  b.parameters() = a.parameters();
  b.restore_optimizer_state(a.optimizer_state());
  g.weights[0] = -0.7f;
  for (int i = 0; i < 3; ++i) {
    a.adam_step(g);
    b.adam_step(g);
  }
  EXPECT_EQ(a.parameters(), b.parameters());
  EXPECT_EQ(a.optimizer_state().first_moment, b.optimizer_state().first_moment);
  EXPECT_EQ(a.optimizer_state().second_moment, b.optimizer_state().second_moment);
  EXPECT_EQ(b.optimizer_state().steps, 5);
  // A fresh optimizer state differs from a continued one.
  LinearHead c(3, 2, 99);
  c.parameters() = a.parameters();
  c.adam_step(g);
  a.adam_step(g);
  EXPECT_NE(a.parameters(), c.parameters());

  EXPECT_THROW(a.restore_optimizer_state(AdamState{{1.0f}, {1.0f}, 1}), Error);
  EXPECT_THROW(a.adam_step(LinearHead::Gradient{{1.0f}, {1.0f}}), Error);
  a.reset_optimizer();
  EXPECT_EQ(a.optimizer_state().steps, 0);
}

TEST(SemanticTrainer, TrainsFOnlyAfterTheSwitch) {
  SemanticTrainer::Settings s;
  s.mapping_iterations = 10;  // switch at 2
  SemanticTrainer trainer(small_tree(), s);
  const std::vector<float> f0 = trainer.head().parameters();
  ImageF sem(2, 2, 4, 0.1f);
  ImageI32 labels(2, 2, 1);
  labels.data = {0, 1, 5, 5};
  ImageF grad;
  SemanticLossValue v = trainer.mapping_iteration(1, sem, labels, 0.2, &grad);
  EXPECT_EQ(trainer.head().parameters(), f0);
  EXPECT_EQ(v.cross, 0.0);
  EXPECT_NEAR(v.total, 0.2 * v.inter, 1e-12);  // the caller's weight is in the total and dL/dH
  ImageF ref;
  semantic_loss(trainer.tree(), trainer.head(), sem, labels, {0.2, 0.0}, {}, nullptr, &ref);
  EXPECT_EQ(grad.data, ref.data);

  v = trainer.mapping_iteration(2, sem, labels, 0.2, &grad);
  EXPECT_NE(trainer.head().parameters(), f0);
  EXPECT_GT(v.cross, 0.0);
  EXPECT_NEAR(v.total, 0.2 * (v.inter + 5 * v.cross), 1e-9);
  EXPECT_EQ(trainer.head().optimizer_state().steps, 1);
  EXPECT_THROW(SemanticTrainer(ClassTree(), s), Error);
}

// Settings::head_from_codes: F starts as the decoder of the tree's codes, so that on every
// class's code F's argmax is that class, and class j's logit is the scale x the levels where
// j's code (its sibling indices) agrees with it.
TEST(SemanticTrainer, HeadFromCodesDecodesEveryCode) {
  SemanticTrainer::Settings s;
  s.head_from_codes = 3.0;
  const SemanticTrainer trainer(small_tree(), s);
  const ClassTree& tree = trainer.tree();
  const int K = tree.num_classes();
  for (float b : std::vector<float>(trainer.head().bias(), trainer.head().bias() + K)) EXPECT_EQ(b, 0.f);
  std::vector<float> logits(static_cast<size_t>(K));
  for (int k = 0; k < K; ++k) {
    const std::vector<float> h = tree.encode(tree.classes()[size_t(k)].id);
    trainer.head().apply(h.data(), logits.data());
    const std::vector<int> code_k = tree.class_code(k);
    for (int j = 0; j < K; ++j) {
      const std::vector<int> code_j = tree.class_code(j);
      int shared = 0;
      for (size_t l = 0; l < code_k.size(); ++l) shared += code_j[l] == code_k[l];
      EXPECT_FLOAT_EQ(logits[size_t(j)], 3.f * float(shared)) << "code of " << k << ", class " << j;
      if (j != k) EXPECT_LT(logits[size_t(j)], logits[size_t(k)]);
    }
  }
  // 0 (the default): PyTorch's initialisation, as LinearHead's own.
  EXPECT_EQ(SemanticTrainer(small_tree(), {}).head().parameters(), LinearHead(tree.dims(), K, 0).parameters());
}
