#pragma once
// The one exception type of the library: every message names the file or the argument at fault.
#include <stdexcept>
#include <string>

namespace hierslam {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace hierslam
