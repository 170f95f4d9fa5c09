#pragma once
// Shared by the harnesses: the readers take file paths, so each input is written to a file
// that lives in memory (memfd_create) and is opened by path as /proc/self/fd/<fd>. One file per
// process, rewritten for every input: nothing touches the disk and nothing is left behind.
//
// The contract every harness checks: a reader either returns or throws hierslam::Error (the
// clear error it promises for bad input). Any other exception escapes LLVMFuzzerTestOneInput,
// which libFuzzer reports as a crash, as it does sanitizer reports, timeouts and
// out-of-memory.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <hierslam/error.h>

namespace hierslam::fuzz {

class InputFile {
 public:
  InputFile() {
    fd_ = memfd_create("hierslam-fuzz-input", 0);
    if (fd_ < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  /// Replaces the file's contents with `size` bytes and returns its path.
  const std::string& write(const uint8_t* data, size_t size) {
    if (ftruncate(fd_, 0) != 0) fail("ftruncate");
    size_t done = 0;
    while (done < size) {
      const ssize_t n = pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      if (n <= 0) fail("pwrite");
      done += static_cast<size_t>(n);
    }
    return path_;
  }

 private:
  [[noreturn]] static void fail(const char* what) {
    std::perror(what);
    std::abort();
  }
  int fd_ = -1;
  std::string path_;
};

/// The one file of this process.
inline InputFile& input_file() {
  static InputFile file;
  return file;
}

/// Runs `read`; a hierslam::Error is an expected outcome, so it is swallowed.
template <typename Read>
void expect_value_or_error(Read&& read) {
  try {
    read();
  } catch (const hierslam::Error&) {
  }
}

}  // namespace hierslam::fuzz
