#pragma once
// Central finite differences of a scalar function of an image, for gradient checks.
#include <hierslam/image.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hierslam::testing {

/// (f(x + h e_i) - f(x - h e_i)) / step for every element i of x, where the step is the one
/// float arithmetic actually took, (x_i + h) - (x_i - h) evaluated in float and divided in
/// double, so the losses (summed in double) give differences accurate to about 1e-12.
template <class Function>
std::vector<double> numeric_gradient(ImageF x, const Function& f, float h = 1e-3f) {
  std::vector<double> grad(x.data.size());
  for (size_t i = 0; i < x.data.size(); ++i) {
    const float original = x.data[i];
    x.data[i] = original + h;
    const float plus = x.data[i];
    const double f_plus = f(x);
    x.data[i] = original - h;
    const float minus = x.data[i];
    const double f_minus = f(x);
    x.data[i] = original;
    grad[i] = (f_plus - f_minus) / (double(plus) - double(minus));
  }
  return grad;
}

/// Largest |analytic - numeric| over the elements.
inline double max_abs_difference(const ImageF& analytic, const std::vector<double>& numeric) {
  double worst = 0;
  for (size_t i = 0; i < numeric.size(); ++i)
    worst = std::max(worst, std::abs(double(analytic.data[i]) - numeric[i]));
  return worst;
}

/// Largest |value| over the elements.
inline double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace hierslam::testing
