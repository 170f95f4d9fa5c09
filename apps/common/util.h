#pragma once
// Small helpers the apps share: medians of timings, the local time for default folder names.
#include <algorithm>
#include <ctime>
#include <string>
#include <vector>

namespace hierslam::cli {

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// YYYYmmdd-HHMMSS, local time.
inline std::string timestamp_now() {
  char buf[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

}  // namespace hierslam::cli
