#pragma once
// The odometry's recent body twists by stamp: a control cycle asks for the twist at its scan's
// time, not for whichever odometry message arrived last.

#include <cstddef>
#include <deque>
#include <optional>

#include "explore/grid/geometry.hpp"

namespace explore::nav {

/// The last `capacity` (stamp, twist) samples, in the order they were added.
class TwistHistory {
 public:
  /// Keeps the newest capacity samples (at least one).
  explicit TwistHistory(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  /// Adds the twist (m/s, rad/s) measured at stamp_s. A stamp before the newest (a reset, a
  /// bag played again) starts the history afresh.
  void Add(double stamp_s, const Twist2& twist) {
    if (!samples_.empty() && stamp_s < samples_.back().stamp_s) samples_.clear();
    samples_.push_back({stamp_s, twist});
    if (samples_.size() > capacity_) samples_.pop_front();
  }

  /// Stamp of the newest sample, seconds; nullopt when empty.
  std::optional<double> newest_stamp_s() const {
    if (samples_.empty()) return std::nullopt;
    return samples_.back().stamp_s;
  }

  /// The newest sample; nullopt when empty.
  std::optional<Twist2> Latest() const {
    if (samples_.empty()) return std::nullopt;
    return samples_.back().twist;
  }

  /// The newest sample stamped at or before stamp_s; the oldest when all are later (the
  /// nearest there is); nullopt when empty.
  std::optional<Twist2> At(double stamp_s) const {
    if (samples_.empty()) return std::nullopt;
    for (auto it = samples_.rbegin(); it != samples_.rend(); ++it) {
      if (it->stamp_s <= stamp_s) return it->twist;
    }
    return samples_.front().twist;
  }

 private:
  struct Sample {
    double stamp_s;
    Twist2 twist;
  };
  std::size_t capacity_;
  std::deque<Sample> samples_;
};

}  // namespace explore::nav
