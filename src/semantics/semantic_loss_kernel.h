#pragma once
// The semantic losses and their vector-Jacobian products, templated on the scalar of the
// per-pixel maths: semantic_loss() runs it in float; the tests also run it in double for the
// finite-difference checks. Sums over pixels are always double, in a fixed order.
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "semantics/loss_tables.h"
#include "semantics/semantic_vjp.h"

namespace hierslam::semantics_detail {

using semantics::TreeLossTables;

// Pixels per chunk and chunks per wave: every chunk sums its own pixels in order, the chunks of
// a wave run in parallel into their own buffers, then are added in chunk order. None of it
// depends on the thread count.
constexpr long long kChunkPixels = 1024;
constexpr long long kWaveChunks = 64;

inline void check_inputs(const ClassTree& tree, const LinearHead& head, const ImageF& semantics,
                         const ImageI32& labels, SemanticLossWeights weights, const ImageU8* mask) {
  const int D = tree.dims();
  if (D == 0) throw Error("semantic_loss: the tree is empty (D = 0)");
  if (semantics.channels != D || semantics.empty())
    throw Error("semantic_loss: the semantic image has " + std::to_string(semantics.channels) +
                " channels, tree '" + tree.name() + "' needs D = " + std::to_string(D));
  if (labels.width != semantics.width || labels.height != semantics.height || labels.channels != 1)
    throw Error("semantic_loss: the label image is " + std::to_string(labels.width) + "x" +
                std::to_string(labels.height) + "x" + std::to_string(labels.channels) + ", expected " +
                std::to_string(semantics.width) + "x" + std::to_string(semantics.height) + "x1");
  if (mask && (mask->width != semantics.width || mask->height != semantics.height || mask->channels != 1))
    throw Error("semantic_loss: the mask must be W x H x 1 like the semantic image");
  if (weights.cross != 0 && (head.dims() != D || head.classes() != tree.num_classes()))
    throw Error("semantic_loss: the head maps " + std::to_string(head.dims()) + " -> " +
                std::to_string(head.classes()) + ", tree '" + tree.name() + "' needs " + std::to_string(D) +
                " -> " + std::to_string(tree.num_classes()));
}

// What every pixel's loss reads: the tree's codes and level blocks, F in Real (W, K x D rows,
// and W^T, D x K, so that both the logits over K and dL/dh over D run along contiguous memory),
// and the terms' scales (weight / N: the losses are means over the N counted pixels).
template <typename Real>
struct LossTables {
  int D = 0, L = 0, K = 0;
  std::vector<int32_t> code;          // K x L: class k's sibling index per level
  std::vector<int32_t> offset, size;  // per level: the block of the embedding
  bool cross = false;
  std::vector<Real> W, WT, b;
  Real inter_scale = 0, cross_scale = 0;

  LossTables(const ClassTree& tree, const LinearHead& head, SemanticLossWeights weights, long long N)
      : D(tree.dims()), L(tree.num_levels()), K(tree.num_classes()), cross(weights.cross != 0) {
    TreeLossTables tables = TreeLossTables::of(tree);
    code = std::move(tables.class_code);
    offset = std::move(tables.level_offset);
    size = std::move(tables.level_size);
    if (N > 0) {
      inter_scale = Real(weights.inter / double(N));
      cross_scale = Real(weights.cross / double(N));
    }
    if (cross) {
      W.assign(head.weights(), head.weights() + static_cast<size_t>(K) * D);
      WT.resize(W.size());
      for (int j = 0; j < K; ++j)
        for (int d = 0; d < D; ++d) WT[static_cast<size_t>(d) * K + j] = W[static_cast<size_t>(j) * D + d];
      b.assign(head.bias(), head.bias() + K);
    }
  }
};

// Per-thread scratch of pixel_loss: the embedding, the logits, the softmax / G (sized for the
// widest level block or K) and dL/dh.
template <typename Real>
struct PixelScratch {
  std::vector<Real> h, z, g, dh;
  explicit PixelScratch(const LossTables<Real>& t)
      : h(t.D), z(std::max(t.K, 1)), g(std::max(t.K, t.D)), dh(t.D) {}
};

// One counted pixel of class k with embedding hp: adds its L_inter and L_cross to the sums and
// leaves dL/dh in scratch.dh; F's gradient is added to (dW, db) when they are given.
//   L_inter = sum over levels of CE(softmax(h's block), the class's code at that level)
//   L_cross = CE(softmax(W h + b), k)
template <typename Real>
void pixel_loss(const LossTables<Real>& t, const float* hp, int k, PixelScratch<Real>& x, double& s_inter,
                double& s_cross, Real* dW, Real* db) {
  for (int d = 0; d < t.D; ++d) {
    x.h[d] = Real(hp[d]);
    x.dh[d] = Real(0);
  }
  for (int l = 0; l < t.L; ++l) {
    const Real* zl = x.h.data() + t.offset[l];
    const int n = t.size[l], target = t.code[static_cast<size_t>(k) * t.L + l];
    Real m;
    const Real s = vjp::shifted_exp(zl, n, x.g.data(), m);
    s_inter += vjp::softmax_cross_entropy(zl, target, m, s);
    vjp::vjp_softmax_cross_entropy_add(x.g.data(), Real(1) / s, n, target, t.inter_scale,
                                       x.dh.data() + t.offset[l]);
  }
  if (!t.cross) return;
  vjp::linear(t.WT.data(), t.b.data(), x.h.data(), t.K, t.D, x.z.data());
  Real m;
  const Real s = vjp::shifted_exp(x.z.data(), t.K, x.g.data(), m);
  s_cross += vjp::softmax_cross_entropy(x.z.data(), k, m, s);
  vjp::vjp_softmax_cross_entropy_in_place(x.g.data(), s, t.K, k, t.cross_scale);  // G = dL/dz
  vjp::vjp_linear_add(t.W.data(), x.h.data(), x.g.data(), t.K, t.D, x.dh.data(), dW, db);
}

// The losses over the image and their gradients. Pixels are summed in chunks of kChunkPixels,
// each chunk in pixel order; a wave of kWaveChunks chunks runs in parallel (F's gradient into
// one buffer per chunk) and the chunks are then added in order: the result does not depend on
// the number of threads.
template <typename Real>
SemanticLossValue semantic_loss_impl(const ClassTree& tree, const LinearHead& head, const ImageF& semantics,
                                     const ImageI32& labels, SemanticLossWeights weights,
                                     const SemanticLossOptions& options, const ImageU8* mask,
                                     ImageF* grad_semantics, LinearHead::Gradient* grad_head) {
  check_inputs(tree, head, semantics, labels, weights, mask);
  const int D = tree.dims(), K = tree.num_classes();
  const long long P = static_cast<long long>(semantics.pixels());

  // The class index of each counted pixel, -1 for the others; N of them.
  size_t counted = 0;
  const std::vector<int32_t> target = semantic_targets(tree, labels, options, mask, &counted).data;
  const long long N = static_cast<long long>(counted);
  const LossTables<Real> tables(tree, head, weights, N);

  if (grad_semantics) *grad_semantics = ImageF(semantics.width, semantics.height, D);
  const bool head_grads = grad_head && tables.cross;
  std::vector<double> grad_w, grad_b;
  if (grad_head) {
    grad_head->weights.assign(static_cast<size_t>(K) * D, 0.0f);
    grad_head->bias.assign(K, 0.0f);
    if (head_grads) {
      grad_w.assign(static_cast<size_t>(K) * D, 0.0);
      grad_b.assign(K, 0.0);
    }
  }
  SemanticLossValue value;
  value.pixels = static_cast<size_t>(N);
  if (N == 0) return value;

  const long long chunks = (P + kChunkPixels - 1) / kChunkPixels;
  std::vector<double> inter_sum(chunks, 0.0), cross_sum(chunks, 0.0);
  const size_t wave = static_cast<size_t>(std::min(kWaveChunks, chunks));
  std::vector<Real> wave_w(head_grads ? wave * K * D : 0);
  std::vector<Real> wave_b(head_grads ? wave * K : 0);

  for (long long first = 0; first < chunks; first += kWaveChunks) {
    const long long last = std::min(chunks, first + kWaveChunks);
    std::fill(wave_w.begin(), wave_w.end(), Real(0));
    std::fill(wave_b.begin(), wave_b.end(), Real(0));
#pragma omp parallel
    {
      PixelScratch<Real> scratch(tables);
#pragma omp for schedule(dynamic, 1)
      for (long long c = first; c < last; ++c) {
        Real* cw = head_grads ? wave_w.data() + static_cast<size_t>(c - first) * K * D : nullptr;
        Real* cb = head_grads ? wave_b.data() + static_cast<size_t>(c - first) * K : nullptr;
        double s_inter = 0, s_cross = 0;
        const long long p_end = std::min(P, (c + 1) * kChunkPixels);
        for (long long p = c * kChunkPixels; p < p_end; ++p) {
          const int k = target[p];
          if (k < 0) continue;  // unlabelled: no loss, zero gradient
          pixel_loss(tables, semantics.data.data() + static_cast<size_t>(p) * D, k, scratch, s_inter, s_cross,
                     cw, cb);
          if (grad_semantics) {
            float* out = grad_semantics->data.data() + static_cast<size_t>(p) * D;
            for (int d = 0; d < D; ++d) out[d] = static_cast<float>(scratch.dh[d]);
          }
        }
        inter_sum[c] = s_inter;
        cross_sum[c] = s_cross;
      }
    }
    // The wave's chunks added in chunk order.
    if (head_grads) {
      for (long long c = first; c < last; ++c) {
        const Real* cw = wave_w.data() + static_cast<size_t>(c - first) * K * D;
        const Real* cb = wave_b.data() + static_cast<size_t>(c - first) * K;
        for (size_t i = 0; i < grad_w.size(); ++i) grad_w[i] += double(cw[i]);
        for (int j = 0; j < K; ++j) grad_b[j] += double(cb[j]);
      }
    }
  }

  double total_inter = 0, total_cross = 0;
  for (long long c = 0; c < chunks; ++c) {
    total_inter += inter_sum[c];
    total_cross += cross_sum[c];
  }
  value.inter = total_inter / double(N);
  value.cross = tables.cross ? total_cross / double(N) : 0.0;
  value.total = weights.inter * value.inter + weights.cross * value.cross;
  if (head_grads) {
    for (size_t i = 0; i < grad_w.size(); ++i) grad_head->weights[i] = static_cast<float>(grad_w[i]);
    for (int j = 0; j < K; ++j) grad_head->bias[j] = static_cast<float>(grad_b[j]);
  }
  return value;
}

}  // namespace hierslam::semantics_detail
