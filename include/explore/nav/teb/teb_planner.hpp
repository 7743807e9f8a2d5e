#pragma once
// The TEB local planner (Rösmann et al.): a timed elastic band from the robot along the global
// path, optimised with Ceres each control cycle under the cost terms in terms/, warm-started
// from the previous cycle. Knows nothing of ROS.

#include <Eigen/Core>

#include <memory>
#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/nav/teb/band.hpp"
#include "explore/nav/teb/teb_options.hpp"
#include "explore/nav/teb/terms/obstacle_term.hpp"

namespace explore::nav::teb {

enum class TebStatus {
  kOk,              ///< a command along an optimised band
  kGoalReached,     ///< within xy and yaw tolerance: the command is zero
  kCollisionAhead,  ///< one of the first band poses is in collision: the command is zero
  kNoPath,          ///< no global path to follow
};

const char* ToString(TebStatus status);

struct TebResult {
  TebStatus status = TebStatus::kNoPath;
  Twist2 cmd;             ///< body-frame command, m/s and rad/s, within the limits
  double solve_ms = 0.0;  ///< wall time of the optimisation
  int iterations = 0;     ///< Ceres iterations used
  double final_cost = 0.0;
};

class TebPlanner {
 public:
  explicit TebPlanner(TebOptions options = {});

  /// One control cycle.
  /// @param robot    robot pose, map frame (metres, radians)
  /// @param velocity measured body twist (m/s, rad/s)
  /// @param path     global path in the map frame, metres, ending at the goal position
  /// @param goal     goal pose, map frame; its yaw is the final heading
  /// @param field    obstacle distance field, map frame
  TebResult Plan(const Pose2& robot, const Twist2& velocity, const std::vector<Eigen::Vector2d>& path,
                 const Pose2& goal, const DistanceField& field);

  /// Forgets the warm start (new goal, teleported robot).
  void Reset() { band_.poses.clear(); band_.dts.clear(); }
  const Band& band() const { return band_; }
  const TebOptions& options() const { return options_; }
  /// Smallest clearance in metres of the footprint at pose (negative: in collision).
  double Clearance(const Pose2& pose, const DistanceField& field) const;

 private:
  /// The part of the path within the horizon from the point nearest to the robot, and whether
  /// it ends at the goal.
  std::vector<Eigen::Vector2d> LocalPath(const Pose2& robot, const std::vector<Eigen::Vector2d>& path,
                                         bool* reaches_goal) const;
  void Optimize(const Twist2& velocity, const std::vector<Eigen::Vector2d>& local_path,
                bool ends_at_goal, const DistanceField& field, TebResult* result);
  Twist2 CommandFromBand() const;

  TebOptions options_;
  Band band_;
};

}  // namespace explore::nav::teb
