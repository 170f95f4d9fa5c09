#pragma once
// The maths of the semantic losses, one small helper per piece, each with its rule: softmax
// cross-entropy and the linear layer F, forward and vector-Jacobian product. The GLSL twins
// (shaders/semantic_loss.glsl) use the same names. Templated on the scalar: float in the
// engine, double in the finite-difference tests.
#include <algorithm>
#include <cmath>

namespace hierslam::semantics_detail::vjp {

/// The shifted exponentials of logits z[0..n): e_i = exp(z_i - m) with m = max z, so that the
/// softmax is e / s. Returns s = sum e_i; `m` is set.
template <typename Real>
inline Real shifted_exp(const Real* z, int n, Real* e, Real& m) {
  m = z[0];
  for (int i = 1; i < n; ++i) m = std::max(m, z[i]);
  Real s = 0;
  for (int i = 0; i < n; ++i) s += (e[i] = std::exp(z[i] - m));
  return s;
}

/// Softmax cross-entropy of logits z against class t: CE = logsumexp(z) - z_t = m + log(s) - z_t
/// (m, s from shifted_exp).
template <typename Real>
inline double softmax_cross_entropy(const Real* z, int t, Real m, Real s) {
  return double(m + std::log(s) - z[t]);
}

/// CE = logsumexp(z) - z_t, with dL/dCE = w: dL/dz_i = w (softmax_i - [i = t]), added to dz.
/// `inv_s` = 1 / s, `e` from shifted_exp.
template <typename Real>
inline void vjp_softmax_cross_entropy_add(const Real* e, Real inv_s, int n, int t, Real w, Real* dz) {
  for (int i = 0; i < n; ++i) dz[i] += w * (e[i] * inv_s - Real(i == t));
}

/// The same rule written in place, over `e` from shifted_exp with sum s:
/// e_i <- w softmax_i - w [i = t] = dL/dz_i.
template <typename Real>
inline void vjp_softmax_cross_entropy_in_place(Real* e, Real s, int n, int t, Real w) {
  const Real q_scale = w / s;
  for (int i = 0; i < n; ++i) e[i] *= q_scale;  // w softmax_i
  e[t] -= w;
}

/// z = W h + b for W K x D (given transposed, WT = W^T, D x K, so that the sum over d runs
/// along contiguous memory): z_j = b_j + sum_d W_jd h_d, added in d order.
template <typename Real>
inline void linear(const Real* WT, const Real* b, const Real* h, int K, int D, Real* z) {
  for (int j = 0; j < K; ++j) z[j] = b[j];
  for (int d = 0; d < D; ++d) {
    const Real hd = h[d];
    const Real* wt = WT + static_cast<size_t>(d) * K;
    for (int j = 0; j < K; ++j) z[j] += hd * wt[j];
  }
}

/// z = W h + b, G = dL/dz: dL/dh = W^T G (added to dh), dL/dW = G h^T (row j += G_j h) and
/// dL/db = G (added to dW, db when they are given).
template <typename Real>
inline void vjp_linear_add(const Real* W, const Real* h, const Real* G, int K, int D, Real* dh, Real* dW,
                           Real* db) {
  for (int j = 0; j < K; ++j) {
    const Real gj = G[j];
    const Real* w = W + static_cast<size_t>(j) * D;
    for (int d = 0; d < D; ++d) dh[d] += gj * w[d];
    if (dW) {
      Real* row = dW + static_cast<size_t>(j) * D;
      for (int d = 0; d < D; ++d) row[d] += gj * h[d];
      db[j] += gj;
    }
  }
}

}  // namespace hierslam::semantics_detail::vjp
