// The device Adam (shaders/adam.comp, train/vulkan/device_adam.h) against the CPU Adam of
// src/optim over several steps, per parameter group with its own learning rate. Skips when
// there is no Vulkan device.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <hierslam/error.h>

#include "optim/adam.h"
#include "train/vulkan/device_adam.h"

using namespace hierslam;

namespace {

std::shared_ptr<vk::Context> device_or_null(std::string& why) {
  try {
    return vk::Context::create("");
  } catch (const Error& e) {
    why = e.what();
    return nullptr;
  }
}

// Relative difference with a tiny absolute floor (a parameter or moment can be ~0).
void expect_close(const std::vector<float>& dev, const std::vector<float>& cpu, const char* what,
                  int step) {
  ASSERT_EQ(dev.size(), cpu.size()) << what;
  size_t bad = 0, first = 0;
  for (size_t i = 0; i < cpu.size(); ++i)
    if (std::abs(dev[i] - cpu[i]) > 1e-6 * std::abs(cpu[i]) + 1e-12 && !bad++) first = i;
  EXPECT_EQ(bad, 0u) << what << " after step " << step << ": " << bad << " of " << cpu.size()
                     << " differ; first [" << first << "] device " << dev[first] << " cpu "
                     << cpu[first];
}

}  // namespace

TEST(VulkanAdam, MatchesCpuAdamOverSteps) {
  std::string why;
  auto ctx = device_or_null(why);
  if (!ctx) GTEST_SKIP() << "no Vulkan device: " << why;

  struct Group {
    size_t n;
    double lr;
  };
  // Sizes that are not multiples of the workgroup, one large enough for several workgroups,
  // learning rates as the mapping config's groups.
  const Group groups[] = {{3 * 1001, 1e-4}, {1001, 1e-3}, {3 * 1001, 2.5e-3}, {77, 5e-2}, {5 * 20000 + 3, 1e-3}};
  std::mt19937 rng(5);
  std::normal_distribution<float> normal(0.f, 1.f);
  for (const Group& gr : groups) {
    SCOPED_TRACE("group of " + std::to_string(gr.n));
    std::vector<float> cpu_params(gr.n), grads(gr.n);
    for (float& p : cpu_params) p = normal(rng);
    optim::Adam cpu;
    cpu.reset(gr.n);
    vk::DeviceAdam dev(ctx);
    dev.reset(gr.n);
    vk::Buffer params(ctx, "params"), grad_buf(ctx, "grads");
    params.ensure(gr.n * sizeof(float));
    grad_buf.ensure(gr.n * sizeof(float));
    params.upload(cpu_params.data(), gr.n * sizeof(float));

    for (int step = 1; step <= 6; ++step) {
      for (size_t i = 0; i < gr.n; ++i)  // gradients of mixed scales, some exactly zero
        grads[i] = i % 97 == 0 ? 0.f : normal(rng) * std::pow(10.f, float(int(i % 5) - 3));
      grad_buf.upload(grads.data(), gr.n * sizeof(float));
      cpu.step(cpu_params.data(), grads.data(), gr.n, gr.lr);
      dev.step(params, grad_buf, gr.n, gr.lr);
      EXPECT_EQ(dev.steps(), cpu.steps());
      std::vector<float> dev_params(gr.n);
      params.download(dev_params.data(), gr.n * sizeof(float));
      expect_close(dev_params, cpu_params, "params", step);
      expect_close(dev.first_moment(), cpu.first_moment(), "first moment", step);
      expect_close(dev.second_moment(), cpu.second_moment(), "second moment", step);
    }
  }
}

TEST(VulkanAdam, RestoreContinuesLikeTheCpu) {
  std::string why;
  auto ctx = device_or_null(why);
  if (!ctx) GTEST_SKIP() << "no Vulkan device: " << why;
  const size_t n = 500;
  std::mt19937 rng(9);
  std::normal_distribution<float> normal(0.f, 1.f);
  std::vector<float> cpu_params(n), grads(n);
  for (float& p : cpu_params) p = normal(rng);
  optim::Adam cpu;
  cpu.reset(n);
  for (int s = 0; s < 3; ++s) {
    for (float& g : grads) g = normal(rng);
    cpu.step(cpu_params.data(), grads.data(), n, 1e-2);
  }
  // The device takes over the CPU's state after 3 steps (a checkpoint restored on the device).
  vk::DeviceAdam dev(ctx);
  dev.restore(cpu.first_moment(), cpu.second_moment(), cpu.steps());
  vk::Buffer params(ctx, "params"), grad_buf(ctx, "grads");
  params.ensure(n * sizeof(float));
  grad_buf.ensure(n * sizeof(float));
  params.upload(cpu_params.data(), n * sizeof(float));
  for (float& g : grads) g = normal(rng);
  grad_buf.upload(grads.data(), n * sizeof(float));
  cpu.step(cpu_params.data(), grads.data(), n, 1e-2);
  dev.step(params, grad_buf, n, 1e-2);
  std::vector<float> dev_params(n);
  params.download(dev_params.data(), n * sizeof(float));
  expect_close(dev_params, cpu_params, "params", 4);
  EXPECT_THROW(dev.step(params, grad_buf, n + 1, 1e-2), Error);
}
