#pragma once
// Small helpers shared by the tests: where the real sample data is, scratch folders.
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <unistd.h>

namespace hierslam::testing {

/// ../shared/data (or $HIERSLAM_SHARED_DATA) when it exists, else "".
inline std::string shared_data_dir() {
  const char* env = std::getenv("HIERSLAM_SHARED_DATA");
  std::string dir = env && *env ? env : HIERSLAM_SHARED_DATA_DEFAULT;
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

/// A fresh, empty scratch folder under the system temp dir, unique to this process and name.
inline std::filesystem::path scratch_dir(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path p = fs::temp_directory_path() /
               ("hierslam-test-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

}  // namespace hierslam::testing

#define HIERSLAM_REQUIRE_SHARED_DATA(var)                                    \
  const std::string var = ::hierslam::testing::shared_data_dir();            \
  if (var.empty()) GTEST_SKIP() << "no shared sample data (set HIERSLAM_SHARED_DATA)"
