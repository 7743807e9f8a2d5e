#pragma once
// The Bullet collision world: walls as static boxes, the robot body as a swept box.

#include <memory>
#include <vector>

#include "explore/grid/geometry.hpp"

namespace explore::sim {

/// Result of sweeping the robot from one pose to another.
struct SweepResult {
  bool hit = false;         ///< the motion was blocked
  double fraction = 1.0;    ///< free fraction of the motion in [0, 1]
  double normal_x = 0.0;    ///< contact normal on the robot, world frame (unit), when hit
  double normal_y = 0.0;
  double point_x = 0.0;     ///< contact point, world frame, metres, when hit
  double point_y = 0.0;
};

/// Static walls and a box-shaped robot body in a btCollisionWorld. Not thread-safe.
class CollisionWorld {
 public:
  /// @param walls          obstacles, world frame, metres
  /// @param robot_length_m robot body along base_link x
  /// @param robot_width_m  robot body along base_link y
  CollisionWorld(const std::vector<Box2>& walls, double robot_length_m, double robot_width_m);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  /// Continuous sweep of the robot body from `from` to `to` (translation and rotation).
  SweepResult Sweep(const Pose2& from, const Pose2& to) const;

  /// True when the robot body at `pose`, grown by margin_m on every side, overlaps a wall.
  bool Overlaps(const Pose2& pose, double margin_m = 0.0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace explore::sim
