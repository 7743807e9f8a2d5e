#include "explore/slam/keyframe_selector.hpp"

#include <cmath>

namespace explore::slam {

bool KeyframeSelector::IsKeyframe(const Pose2& odom_pose) const {
  if (!last_) return true;
  const Pose2 d = Between(*last_, odom_pose);
  return std::hypot(d.x, d.y) >= options_.min_travel_distance_m ||
         std::abs(d.yaw) >= options_.min_travel_heading_rad;
}

}  // namespace explore::slam
