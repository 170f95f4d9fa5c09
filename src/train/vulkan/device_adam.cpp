#include "train/vulkan/device_adam.h"

#include <cmath>
#include <string>

#include <hierslam/error.h>

#include "raster/vulkan/push_constants.h"

namespace hierslam::vk {

DeviceAdam::DeviceAdam(std::shared_ptr<Context> ctx, DeviceAdamSettings settings)
    : ctx_(ctx), settings_(settings), kernel_(ctx, "adam"), m_(ctx, "adam first moment"),
      v_(ctx, "adam second moment") {}

void DeviceAdam::reset(size_t n) {
  n_ = n;
  t_ = 0;
  m_.ensure(n * sizeof(float));
  v_.ensure(n * sizeof(float));
  Batch batch(ctx_);
  batch.fill(m_, 0u, n * sizeof(float));
  batch.fill(v_, 0u, n * sizeof(float));
  batch.submit_and_wait();
}

void DeviceAdam::step(Batch& batch, Buffer& params, const Buffer& grads, size_t n, double lr) {
  if (n != n_)
    throw Error("DeviceAdam: " + std::to_string(n) + " parameters, state sized for " +
                std::to_string(n_));
  if (n > 0xffffffffull) throw Error("DeviceAdam: more than 2^32 parameters in one group");
  if (params.size() < n * sizeof(float) || grads.size() < n * sizeof(float))
    throw Error("DeviceAdam: buffer '" + params.name() + "' or '" + grads.name() + "' is smaller than " +
                std::to_string(n) + " floats");
  ++t_;
  // Bias corrections folded into the step size and the epsilon, as optim::Adam (and PyTorch).
  const double c1 = 1.0 - std::pow(settings_.beta1, t_), c2 = 1.0 - std::pow(settings_.beta2, t_);
  AdamPush push{};
  push.count = uint32_t(n);
  push.b1 = float(settings_.beta1);
  push.b2 = float(settings_.beta2);
  push.eps = float(settings_.eps);
  push.step = float(lr / c1);
  push.inv_sqrt_c2 = float(1.0 / std::sqrt(c2));
  batch.dispatch_items(kernel_, {{"params", &params}, {"grads", &grads}, {"m", &m_}, {"v", &v_}}, push, n);
}

void DeviceAdam::step(Buffer& params, const Buffer& grads, size_t n, double lr) {
  Batch batch(ctx_);
  step(batch, params, grads, n, lr);
  batch.submit_and_wait();
}

void DeviceAdam::compact(Batch& batch, Compaction& compaction, uint32_t stride) {
  if (n_ != size_t(compaction.count()) * stride)
    throw Error("DeviceAdam: prune of " + std::to_string(compaction.count()) + " x " +
                std::to_string(stride) + " parameters, state sized for " + std::to_string(n_));
  compaction.record(batch, m_, stride);
  compaction.record(batch, v_, stride);
  n_ = size_t(compaction.kept()) * stride;
}

std::vector<float> DeviceAdam::first_moment() const {
  std::vector<float> out(n_);
  if (n_) m_.download(out.data(), n_ * sizeof(float));
  return out;
}

std::vector<float> DeviceAdam::second_moment() const {
  std::vector<float> out(n_);
  if (n_) v_.download(out.data(), n_ * sizeof(float));
  return out;
}

void DeviceAdam::restore(const std::vector<float>& m, const std::vector<float>& v, int steps) {
  if (m.size() != v.size()) throw Error("DeviceAdam::restore: moment sizes differ");
  n_ = m.size();
  t_ = steps;
  m_.ensure(n_ * sizeof(float));
  v_.ensure(n_ * sizeof(float));
  if (n_) {
    m_.upload(m.data(), n_ * sizeof(float));
    v_.upload(v.data(), n_ * sizeof(float));
  }
}

}  // namespace hierslam::vk
