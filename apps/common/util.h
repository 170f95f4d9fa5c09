#pragma once
// Small helpers the apps share: medians of timings, the local time for default folder names,
// comma-separated lists.
#include <algorithm>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

namespace hierslam::cli {

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The non-empty items of a `sep`-separated list ("cpu,vulkan").
inline std::vector<std::string> split(const std::string& s, char sep = ',') {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, sep);)
    if (!item.empty()) out.push_back(item);
  return out;
}

/// YYYYmmdd-HHMMSS, local time.
inline std::string timestamp_now() {
  char buf[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

}  // namespace hierslam::cli
