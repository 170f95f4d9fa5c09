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

namespace hierslam::semantics_detail {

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

template <typename Real>
SemanticLossValue semantic_loss_impl(const ClassTree& tree, const LinearHead& head, const ImageF& semantics,
                                     const ImageI32& labels, SemanticLossWeights weights,
                                     const SemanticLossOptions& options, const ImageU8* mask,
                                     ImageF* grad_semantics, LinearHead::Gradient* grad_head) {
  check_inputs(tree, head, semantics, labels, weights, mask);
  const int D = tree.dims(), L = tree.num_levels(), K = tree.num_classes();
  const bool cross = weights.cross != 0;
  const long long P = static_cast<long long>(semantics.pixels());

  // The class index of each counted pixel, -1 for the others; N of them.
  size_t counted = 0;
  const std::vector<int32_t> target = semantic_targets(tree, labels, options, mask, &counted).data;
  const long long N = static_cast<long long>(counted);
  // Per class the code (sibling index per level) and the level blocks' offsets and sizes.
  std::vector<int> code(static_cast<size_t>(K) * L), offset(L), size(L);
  for (int k = 0; k < K; ++k) {
    const std::vector<int> c = tree.class_code(k);
    std::copy(c.begin(), c.end(), code.begin() + static_cast<size_t>(k) * L);
  }
  for (int l = 0; l < L; ++l) {
    offset[l] = tree.level_offset(l);
    size[l] = tree.level_size(l);
  }

  if (grad_semantics) *grad_semantics = ImageF(semantics.width, semantics.height, D);
  std::vector<double> grad_w, grad_b;
  if (grad_head) {
    grad_head->weights.assign(static_cast<size_t>(K) * D, 0.0f);
    grad_head->bias.assign(K, 0.0f);
    if (cross) {
      grad_w.assign(static_cast<size_t>(K) * D, 0.0);
      grad_b.assign(K, 0.0);
    }
  }
  SemanticLossValue value;
  value.pixels = static_cast<size_t>(N);
  if (N == 0) return value;

  // Mean over the N counted pixels, times the term's weight: the scales of dL/dz.
  const Real inter_scale = Real(weights.inter / double(N));
  const Real cross_scale = Real(weights.cross / double(N));
  const float* Wf = head.weights();
  const float* bf = head.bias();
  // F's parameters in Real: W (K x D rows) and also W^T (D x K), so that both the logits
  // (over K) and dL/dh (over D) run along contiguous memory; b.
  std::vector<Real> Wr, WTr, br;
  if (cross) {
    Wr.assign(Wf, Wf + static_cast<size_t>(K) * D);
    WTr.resize(Wr.size());
    for (int j = 0; j < K; ++j)
      for (int d = 0; d < D; ++d) WTr[static_cast<size_t>(d) * K + j] = Wr[static_cast<size_t>(j) * D + d];
    br.assign(bf, bf + K);
  }

  const long long chunks = (P + kChunkPixels - 1) / kChunkPixels;
  std::vector<double> inter_sum(chunks, 0.0), cross_sum(chunks, 0.0);
  const bool head_grads = grad_head && cross;
  const size_t wave = static_cast<size_t>(std::min(kWaveChunks, chunks));
  std::vector<Real> wave_w(head_grads ? wave * K * D : 0);
  std::vector<Real> wave_b(head_grads ? wave * K : 0);

  for (long long first = 0; first < chunks; first += kWaveChunks) {
    const long long last = std::min(chunks, first + kWaveChunks);
    std::fill(wave_w.begin(), wave_w.end(), Real(0));
    std::fill(wave_b.begin(), wave_b.end(), Real(0));
#pragma omp parallel
    {
      // g: the softmax / G, sized for the widest level block or K.
      std::vector<Real> h(D), z(std::max(K, 1)), g(std::max(K, D)), dh(D);
#pragma omp for schedule(dynamic, 1)
      for (long long c = first; c < last; ++c) {
        Real* cw = head_grads ? wave_w.data() + static_cast<size_t>(c - first) * K * D : nullptr;
        Real* cb = head_grads ? wave_b.data() + static_cast<size_t>(c - first) * K : nullptr;
        double s_inter = 0, s_cross = 0;
        const long long p_end = std::min(P, (c + 1) * kChunkPixels);
        for (long long p = c * kChunkPixels; p < p_end; ++p) {
          const int k = target[p];
          if (k < 0) continue;  // unlabelled: no loss, zero gradient
          const float* hp = semantics.data.data() + static_cast<size_t>(p) * D;
          for (int d = 0; d < D; ++d) {
            h[d] = Real(hp[d]);
            dh[d] = Real(0);
          }

          // L_inter: per level, CE(softmax(z), t) = logsumexp(z) - z_t over the block's slots.
          // Softmax CE: dL/dz_i = p_i - [i = t], times w1 / N.
          for (int l = 0; l < L; ++l) {
            const Real* zl = h.data() + offset[l];
            const int n = size[l], t = code[static_cast<size_t>(k) * L + l];
            Real* e = g.data();  // exp(z - max), reused as the softmax
            Real m = zl[0];
            for (int i = 1; i < n; ++i) m = std::max(m, zl[i]);
            Real s = 0;
            for (int i = 0; i < n; ++i) s += (e[i] = std::exp(zl[i] - m));
            s_inter += double(m + std::log(s) - zl[t]);
            const Real inv = Real(1) / s;
            for (int i = 0; i < n; ++i) dh[offset[l] + i] += inter_scale * (e[i] * inv - Real(i == t));
          }

          if (cross) {
            // Linear: z = W h + b (K logits), z_j = b_j + sum_d W_jd h_d added in d order.
            for (int j = 0; j < K; ++j) z[j] = br[j];
            for (int d = 0; d < D; ++d) {
              const Real hd = h[d];
              const Real* wt = WTr.data() + static_cast<size_t>(d) * K;
              for (int j = 0; j < K; ++j) z[j] += hd * wt[j];
            }
            // L_cross = logsumexp(z) - z_k. Softmax CE: G = dL/dz = (q - onehot(k)) * w2 / N.
            Real m = z[0];
            for (int j = 1; j < K; ++j) m = std::max(m, z[j]);
            Real s = 0;
            for (int j = 0; j < K; ++j) s += (g[j] = std::exp(z[j] - m));
            s_cross += double(m + std::log(s) - z[k]);
            const Real q_scale = cross_scale / s;
            for (int j = 0; j < K; ++j) g[j] *= q_scale;  // q_j * w2 / N
            g[k] -= cross_scale;
            // Linear D = W X + b with G = dL/dD: dL/dX = W^T G (into dL/dh),
            // dL/dW = G X^T (row j += G_j h), dL/db = G.
            for (int j = 0; j < K; ++j) {
              const Real gj = g[j];
              const Real* w = Wr.data() + static_cast<size_t>(j) * D;
              for (int d = 0; d < D; ++d) dh[d] += gj * w[d];
              if (cw) {
                Real* row = cw + static_cast<size_t>(j) * D;
                for (int d = 0; d < D; ++d) row[d] += gj * h[d];
                cb[j] += gj;
              }
            }
          }

          if (grad_semantics) {
            float* out = grad_semantics->data.data() + static_cast<size_t>(p) * D;
            for (int d = 0; d < D; ++d) out[d] = static_cast<float>(dh[d]);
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
  value.cross = cross ? total_cross / double(N) : 0.0;
  value.total = weights.inter * value.inter + weights.cross * value.cross;
  if (head_grads) {
    for (size_t i = 0; i < grad_w.size(); ++i) grad_head->weights[i] = static_cast<float>(grad_w[i]);
    for (int j = 0; j < K; ++j) grad_head->bias[j] = static_cast<float>(grad_b[j]);
  }
  return value;
}

}  // namespace hierslam::semantics_detail
