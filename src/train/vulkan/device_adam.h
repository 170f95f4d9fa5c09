#pragma once
// Adam on device buffers: the device twin of optim::Adam (src/optim/adam.h), one per parameter
// group, so that a mapping iteration can keep parameters, gradients and moments on the device.
// The update is shaders/adam.comp; the step count and the bias corrections live on the host
// and are computed in double exactly as the CPU does:
//   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
// (raster/ may not use optim/, so the hyper-parameters are repeated here with the same
// defaults as optim::AdamSettings.)
#include <cstddef>
#include <memory>
#include <vector>

#include "raster/vulkan/batch.h"
#include "raster/vulkan/buffer.h"
#include "train/vulkan/compaction.h"
#include "raster/vulkan/kernel.h"

namespace hierslam::vk {

struct DeviceAdamSettings {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-15;  // the reference's mapping eps, as optim::AdamSettings
};

class DeviceAdam {
 public:
  explicit DeviceAdam(std::shared_ptr<Context> ctx, DeviceAdamSettings settings = {});

  /// Zero moments and step count, sized for n parameters.
  void reset(size_t n);
  /// Records one update of params[0..n) with grads[0..n) (float buffers) and step size lr into
  /// `batch` (the caller submits, e.g. after the backward pass of the same iteration).
  void step(Batch& batch, Buffer& params, const Buffer& grads, size_t n, double lr);
  /// The same, submitted and waited for.
  void step(Buffer& params, const Buffer& grads, size_t n, double lr);

  /// Records the compaction of the moments by `compaction`'s last select() (a device prune;
  /// `stride` parameters per Gaussian); size() becomes the survivors'.
  void compact(Batch& batch, Compaction& compaction, uint32_t stride);

  size_t size() const { return n_; }
  int steps() const { return t_; }
  /// The moments, downloaded (as optim::Adam's first_moment() / second_moment()).
  std::vector<float> first_moment() const;
  std::vector<float> second_moment() const;
  /// Uploads a saved state (as optim::Adam::restore).
  void restore(const std::vector<float>& m, const std::vector<float>& v, int steps);

 private:
  std::shared_ptr<Context> ctx_;
  DeviceAdamSettings settings_;
  Kernel kernel_;
  Buffer m_, v_;
  size_t n_ = 0;
  int t_ = 0;
};

}  // namespace hierslam::vk
