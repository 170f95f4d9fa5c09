#pragma once
// The comparison the device-loss tests share: a device result against the CPU reference, value
// by value, |dev - cpu| <= 1e-4 |cpu| + 1e-6 max |cpu| (a relative tolerance with a floor
// scaled to the field, since many gradients are ~0).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace hierslam::testing {

/// Expects every value within the tolerance; returns the largest |dev - cpu| / tolerance
/// (<= 1 passes; NaN counts as the worst).
inline double expect_within_tolerance(const std::vector<float>& dev, const std::vector<float>& cpu,
                                      const std::string& what) {
  EXPECT_EQ(dev.size(), cpu.size()) << what;
  if (dev.size() != cpu.size()) return 0;
  double max_abs = 0;
  for (float c : cpu) max_abs = std::max(max_abs, double(std::abs(c)));
  const double floor = 1e-6 * max_abs;
  size_t bad = 0, first = 0;
  double worst = 0;
  for (size_t i = 0; i < cpu.size(); ++i) {
    const double err = std::abs(double(dev[i]) - double(cpu[i]));
    const double tol = 1e-4 * std::abs(double(cpu[i])) + floor;
    const double ratio = tol > 0 ? err / tol : (err > 0 ? INFINITY : 0);
    if (!(ratio <= worst)) worst = ratio;
    if (!(ratio <= 1) && !bad++) first = i;
  }
  EXPECT_EQ(bad, 0u) << what << ": " << bad << " of " << cpu.size() << " differ; first [" << first
                     << "] device " << dev[first] << " cpu " << cpu[first];
  return worst;
}

}  // namespace hierslam::testing
