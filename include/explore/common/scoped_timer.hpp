#pragma once
// Wall-time counters for profiling statistics. They only observe: no result depends on them.

#include <algorithm>
#include <chrono>

namespace explore {

/// Adds the wall time of its scope to a counter, seconds.
class ScopedTimer {
 public:
  /// Adds the scope's wall time to *total_s and, if given, raises *longest_s to it.
  explicit ScopedTimer(double* total_s, double* longest_s = nullptr)
      : total_s_(total_s), longest_s_(longest_s), start_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() {
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    *total_s_ += s;
    if (longest_s_) *longest_s_ = std::max(*longest_s_, s);
  }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double* total_s_;
  double* longest_s_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace explore
