#include "optim/adam.h"

#include <cmath>
#include <string>

#include <hierslam/error.h>

namespace hierslam::optim {

void Adam::reset(size_t n) {
  m_.assign(n, 0.f);
  v_.assign(n, 0.f);
  t_ = 0;
}

void adam_update(const AdamSettings& settings, int t, float* params, const float* grads, float* m, float* v,
                 size_t n, double lr) {
  const float b1 = float(settings.beta1), b2 = float(settings.beta2);
  const float eps = float(settings.eps);
  // Bias corrections folded into the step size and the epsilon, as PyTorch does.
  const double c1 = 1.0 - std::pow(settings.beta1, t), c2 = 1.0 - std::pow(settings.beta2, t);
  const float step = float(lr / c1);
  const float inv_sqrt_c2 = float(1.0 / std::sqrt(c2));
  // Vectorised (simd: the four arrays never overlap; -fno-math-errno for this library, see its
  // CMakeLists.txt): scalar, a square root and a division per entry took ~40 ms a step for
  // 816k Gaussians' 27 embedding values. Vector square roots and divisions round as the scalar
  // ones do: the same bits.
#pragma omp parallel for simd schedule(static)
  for (long long ii = 0; ii < static_cast<long long>(n); ++ii) {
    const size_t i = size_t(ii);
    const float g = grads[i];
    m[i] = b1 * m[i] + (1.f - b1) * g;
    v[i] = b2 * v[i] + (1.f - b2) * g * g;
    params[i] -= step * m[i] / (std::sqrt(v[i]) * inv_sqrt_c2 + eps);
  }
}

void Adam::step(float* params, const float* grads, size_t n, double lr) {
  if (n != m_.size())
    throw Error("Adam: " + std::to_string(n) + " parameters, state sized for " +
                std::to_string(m_.size()));
  ++t_;
  adam_update(settings_, t_, params, grads, m_.data(), v_.data(), n, lr);
}

void Adam::remove_if(const std::vector<unsigned char>& remove, size_t stride) {
  if (remove.size() * stride != m_.size())
    throw Error("Adam::remove_if: flags do not match the state size");
  size_t kept = 0;
  for (size_t i = 0; i < remove.size(); ++i) {
    if (remove[i]) continue;
    for (size_t k = 0; k < stride; ++k) {
      m_[kept * stride + k] = m_[i * stride + k];
      v_[kept * stride + k] = v_[i * stride + k];
    }
    ++kept;
  }
  m_.resize(kept * stride);
  v_.resize(kept * stride);
}

void Adam::grow(size_t count) {
  m_.resize(m_.size() + count, 0.f);
  v_.resize(v_.size() + count, 0.f);
}

void Adam::restore(std::vector<float> m, std::vector<float> v, int steps) {
  if (m.size() != v.size()) throw Error("Adam::restore: moment sizes differ");
  m_ = std::move(m);
  v_ = std::move(v);
  t_ = steps;
}

}  // namespace hierslam::optim
