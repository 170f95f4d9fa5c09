// The linear head F (D -> K) and its Adam (the optim layer's update rule).
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <cmath>
#include <random>
#include <string>
#include <utility>

#include "optim/adam.h"

namespace hierslam {

LinearHead::LinearHead(int dims, int classes, uint32_t seed) : dims_(dims), classes_(classes) {
  if (dims < 1 || classes < 1)
    throw Error("LinearHead: needs dims >= 1 and classes >= 1, got " + std::to_string(dims) + " and " +
                std::to_string(classes));
  const size_t n = static_cast<size_t>(classes) * dims + classes;
  params_.resize(n);
  // PyTorch's Conv2d default (kaiming_uniform with a = sqrt(5), and its bias rule) is
  // U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for both, fan_in = D. The uniform draw is built from
  // the generator's bits, not std::uniform_real_distribution, so it is the same everywhere.
  std::mt19937 rng(seed);
  const double bound = 1.0 / std::sqrt(double(dims));
  for (float& p : params_) {
    const double u = double(rng() >> 8) * (1.0 / 16777216.0);  // [0, 1), 24 bits
    p = static_cast<float>((2.0 * u - 1.0) * bound);
  }
  reset_optimizer();
}

void LinearHead::apply(const float* h, float* logits) const {
  const float* W = weights();
  const float* b = bias();
  // logits[k] = b[k] + W[k][0] h[0] + W[k][1] h[1] + ... in this order (the losses' order).
  for (int k = 0; k < classes_; ++k) {
    const float* w = W + static_cast<size_t>(k) * dims_;
    float s = b[k];
    for (int d = 0; d < dims_; ++d) s += w[d] * h[d];
    logits[k] = s;
  }
}

void LinearHead::reset_optimizer() {
  adam_.first_moment.assign(params_.size(), 0.0f);
  adam_.second_moment.assign(params_.size(), 0.0f);
  adam_.steps = 0;
}

void LinearHead::adam_step(const Gradient& gradient) {
  const size_t nw = static_cast<size_t>(classes_) * dims_;
  if (gradient.weights.size() != nw || gradient.bias.size() != static_cast<size_t>(classes_))
    throw Error("LinearHead::adam_step: gradient of " + std::to_string(gradient.weights.size()) + " weights and " +
                std::to_string(gradient.bias.size()) + " biases, the head has " + std::to_string(nw) + " and " +
                std::to_string(classes_));
  std::vector<float> g(params_.size());
  std::copy(gradient.weights.begin(), gradient.weights.end(), g.begin());
  std::copy(gradient.bias.begin(), gradient.bias.end(), g.begin() + nw);
  if (adam_.first_moment.size() != g.size() || adam_.second_moment.size() != g.size())
    throw Error("LinearHead::adam_step: Adam moments of " + std::to_string(adam_.first_moment.size()) +
                " values, the head has " + std::to_string(g.size()) + " parameters (reset_optimizer first)");
  // The update on the head's own moments (the checkpointed AdamState), in place.
  optim::AdamSettings settings;
  settings.beta1 = beta1_;
  settings.beta2 = beta2_;
  settings.eps = eps_;
  ++adam_.steps;
  optim::adam_update(settings, adam_.steps, params_.data(), g.data(), adam_.first_moment.data(),
                     adam_.second_moment.data(), g.size(), lr_);
}

void LinearHead::restore_optimizer_state(AdamState state) {
  if (state.first_moment.size() != params_.size() || state.second_moment.size() != params_.size() ||
      state.steps < 0)
    throw Error("LinearHead::restore_optimizer_state: a state of " + std::to_string(state.first_moment.size()) +
                " / " + std::to_string(state.second_moment.size()) + " moments, the head has " +
                std::to_string(params_.size()) + " parameters");
  adam_ = std::move(state);
}

}  // namespace hierslam
