#pragma once
// Small helpers shared by the tests: where the real sample data is, scratch folders, files as
// bytes, and the message of an expected hierslam::Error.
#include <gtest/gtest.h>
#include <hierslam/error.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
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

/// The whole file as bytes ("" when it cannot be read).
inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `f`, expects a hierslam::Error and returns its message (a test failure when none comes).
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a hierslam::Error";
  return "";
}

inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace hierslam::testing

#define HIERSLAM_REQUIRE_SHARED_DATA(var)                                    \
  const std::string var = ::hierslam::testing::shared_data_dir();            \
  if (var.empty()) GTEST_SKIP() << "no shared sample data (set HIERSLAM_SHARED_DATA)"
