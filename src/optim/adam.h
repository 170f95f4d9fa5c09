#pragma once
// Adam (Kingma & Ba) over flat float buffers, one optimizer per parameter group so that each
// group has its own learning rate (as the reference's per-parameter groups). Its device twin
// is a compute shader with the same update.
#include <cstddef>
#include <vector>

namespace hierslam::optim {

struct AdamSettings {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-15;  // the reference's mapping eps
};

/// One Adam update of params[0..n) on moments m, v held by the caller, as step `t` (counted
/// from 1: the bias corrections' exponent):
///   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
///   p -= lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps).
void adam_update(const AdamSettings& settings, int t, float* params, const float* grads, float* m, float* v,
                 size_t n, double lr);

class Adam {
 public:
  explicit Adam(AdamSettings settings = {}) : settings_(settings) {}

  /// Forgets the moments and the step count, sized for n parameters.
  void reset(size_t n);
  /// One update of params[0..n) with gradients grads[0..n) and step size lr (adam_update on
  /// the optimizer's moments, as its next step).
  void step(float* params, const float* grads, size_t n, double lr);
  /// Keeps the moments of the entries whose flag is zero, in order (after a map prune).
  void remove_if(const std::vector<unsigned char>& remove, size_t stride);
  /// Appends zero moments for `count` new entries.
  void grow(size_t count);

  size_t size() const { return m_.size(); }
  int steps() const { return t_; }
  const std::vector<float>& first_moment() const { return m_; }
  const std::vector<float>& second_moment() const { return v_; }
  /// Restores a state saved from first_moment(), second_moment() and steps().
  void restore(std::vector<float> m, std::vector<float> v, int steps);

 private:
  AdamSettings settings_;
  std::vector<float> m_, v_;
  int t_ = 0;
};

}  // namespace hierslam::optim
