#pragma once
// A progress line for long work: count, rate, ETA and a caller-supplied status, redrawn in
// place on a terminal and printed every ~10 % otherwise (logs stay short).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace hierslam::cli {

class Progress {
 public:
  Progress(std::string what, size_t total)
      : what_(std::move(what)), total_(total), start_(Clock::now()), tty_(isatty(fileno(stderr))) {}

  /// Call after item `done` (1-based) finished.
  void update(size_t done, const std::string& status = "") {
    const double elapsed = seconds();
    const double rate = done > 0 ? elapsed / double(done) : 0.0;
    const double eta = rate * double(total_ - std::min(done, total_));
    const int pct = total_ ? int(100.0 * double(done) / double(total_)) : 100;
    if (!tty_ && done != total_ && pct < next_pct_) return;
    next_pct_ = pct + 10;
    std::fprintf(stderr, "%s%s %zu/%zu (%d%%)  %.2f s/item  ETA %s  %s%s", tty_ ? "\r\033[K" : "",
                 what_.c_str(), done, total_, pct, rate, format_time(eta).c_str(), status.c_str(),
                 tty_ ? "" : "\n");
    if (tty_ && done == total_) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  static std::string format_time(double s) {
    char buf[32];
    const int t = int(s + 0.5);
    if (t >= 3600) std::snprintf(buf, sizeof buf, "%dh%02dm", t / 3600, (t / 60) % 60);
    else std::snprintf(buf, sizeof buf, "%dm%02ds", t / 60, t % 60);
    return buf;
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_;
  size_t total_;
  Clock::time_point start_;
  bool tty_;
  int next_pct_ = 0;
};

}  // namespace hierslam::cli
