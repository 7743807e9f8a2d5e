#pragma once
// The timed elastic band: poses joined by time intervals, from the robot to the local goal.

#include <Eigen/Core>

#include <vector>

#include "explore/grid/geometry.hpp"

namespace explore::nav::teb {

struct Band {
  std::vector<Pose2> poses;  ///< poses[0] is the robot, poses.back() the local goal
  std::vector<double> dts;   ///< dts[i] is the time from poses[i] to poses[i + 1], seconds

  size_t size() const { return poses.size(); }
  double duration_s() const;
  /// Straight-line band from start to goal with steps of about dt_ref at max_speed.
  static Band Straight(const Pose2& start, const Pose2& goal, double dt_ref_s, double speed_mps,
                       int min_samples);
  /// Band through the given waypoints (metres), headings along the path, ends fixed.
  static Band FromPath(const Pose2& start, const std::vector<Eigen::Vector2d>& path,
                       const Pose2& goal, double dt_ref_s, double speed_mps, int min_samples);
  /// Splits steps longer than dt_ref + hysteresis and merges shorter than dt_ref - hysteresis,
  /// keeping between min_samples and max_samples poses. Returns true if the band changed.
  bool Resize(double dt_ref_s, double hysteresis_s, int min_samples, int max_samples);
  /// Drops poses before the one nearest to the robot and puts the robot at poses[0].
  void PruneAndStart(const Pose2& robot);
  /// Replaces the last pose by goal, re-timing the last step.
  void SetGoal(const Pose2& goal, double speed_mps);
};

}  // namespace explore::nav::teb
