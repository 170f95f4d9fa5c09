// The maths of the semantic losses, one small helper per piece, each with its rule: the GLSL
// twin of src/semantics/semantic_vjp.h (same names without the namespace, same rules, same
// operation order as the CPU reference where the kernels compute the same thing). The device
// kernels find the softmax statistics online (a running maximum and sum) where the CPU makes
// two passes; the rules are the same.
#ifndef HS_SEMANTIC_VJP_GLSL
#define HS_SEMANTIC_VJP_GLSL

/// Softmax cross-entropy of logits z against class t, from m = max z and s = sum exp(z - m):
/// CE = logsumexp(z) - z_t = m + log(s) - z_t.
float softmax_cross_entropy(float m, float s, float z_t) { return m + log(s) - z_t; }

/// CE = logsumexp(z) - z_t with dL/dCE = w: dL/dz_i = w (softmax_i - [i = t]), softmax_i =
/// e_i / s with e_i = exp(z_i - m); `inv_s` = 1 / s.
float vjp_softmax_cross_entropy(float e_i, float inv_s, bool is_target, float w) {
  return w * (e_i * inv_s - (is_target ? 1.0 : 0.0));
}

/// The same rule in the form the cross term uses: dL/dz_j = e_j (w / s) - [j = t] w, with
/// `qs` = w / s.
float vjp_softmax_cross_entropy_scaled(float e_j, float qs, bool is_target, float w) {
  float G = e_j * qs;  // w softmax_j
  if (is_target) G -= w;
  return G;
}

/// One logit z into the online softmax statistics (m, s) = (max so far, sum of exp(z_j - m)):
/// a new maximum rescales the sum by exp(m_old - z) and adds 1, another logit adds exp(z - m);
/// one exp either way, exp(-|z - m|). `rescale` and `term` are that step's factors
/// (s <- s rescale + term), for sums over the classes kept beside s (the cross term's A).
void online_softmax_add(float z, inout float m, inout float s, out float rescale, out float term) {
  const float d = exp(-abs(z - m));
  const bool larger = z > m;
  rescale = larger ? d : 1.0;
  term = larger ? 1.0 : d;
  m = larger ? z : m;
  s = s * rescale + term;
}

/// z = W h + b with G = dL/dz = softmax-CE's (q - onehot(k)) w: dL/dh = W^T G = sum_j G_j W_j
/// = (w / s) A - w W_k, with A = sum_j exp(z_j - m) W_j and `qs` = w / s.
vec4 vjp_linear_softmax_cross_entropy(vec4 A, float qs, float w, vec4 W_k) { return A * qs - w * W_k; }

#endif
