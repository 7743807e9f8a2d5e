#pragma once
// Decides which scans become pose-graph keyframes, from odometry travel (open_karto's rule).

#include <optional>

#include "explore/grid/geometry.hpp"

namespace explore::slam {

struct KeyframeSelectorOptions {
  /// A scan becomes a keyframe once odometry moved this far since the last one, metres.
  double min_travel_distance_m = 0.2;
  /// ... or turned this much, radians (10 degrees).
  double min_travel_heading_rad = 0.17453292519943295;
};

/// Travel-based keyframe selection. A robot standing still adds no keyframes, so the graph and
/// the map stay bounded.
class KeyframeSelector {
 public:
  explicit KeyframeSelector(const KeyframeSelectorOptions& options) : options_(options) {}

  /// True when odom_pose (metres, radians) is far enough from the last accepted keyframe; the
  /// first scan after construction or Reset() always qualifies.
  bool IsKeyframe(const Pose2& odom_pose) const;
  /// Records odom_pose as the latest keyframe.
  void Accept(const Pose2& odom_pose) { last_ = odom_pose; }
  void Reset() { last_.reset(); }

 private:
  KeyframeSelectorOptions options_;
  std::optional<Pose2> last_;
};

}  // namespace explore::slam
