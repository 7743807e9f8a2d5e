#pragma once
// The in-process backend (DESIGN.md "two backends, one core"): the simulator, the SLAM and the
// navigator of the ROS graph stepped directly, one decision at a time, with the same rates,
// rules and timeouts in sim time as train.launch in lockstep:
//  - physics at the simulator's rate, a scan every 1 / lidar rate;
//  - each scan goes to the SLAM, then (as explore_nav with control_on_scan) one control cycle
//    with the pose map -> base_link = SLAM map -> odom composed with the odometry;
//  - the map is rebuilt after new keyframes at most every map_update_interval_s (explore_slam)
//    and reaches the navigator map_latency_s later (explore_nav in lockstep);
//  - a goal ends as move_base's does (reached, or aborted: no_path, collision, stuck,
//    timed_out), or after goal_timeout_s (the decision node cancels it); then the robot stands
//    for map_wait_s, as explore_nav holds sim time between goals (hold_between_goals), and the
//    goal is scored on the first map within it, as the decision node picks it.
// Deterministic for a seed: no threads, and no wall-clock budgets (see WithRobot).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/grid/grid_map.hpp"
#include "explore/grid/world.hpp"
#include "explore/nav/navigator.hpp"
#include "explore/sim/simulator.hpp"
#include "explore/slam/slam.hpp"

namespace explore::env {

struct ExploreEnvOptions {
  sim::SimulatorOptions sim;       ///< config/sim.yaml + config/robot.yaml
  slam::SlamOptions slam;          ///< config/slam.yaml; sensor_pose is set from the lidar mount
  nav::NavigatorOptions nav;       ///< config/nav.yaml; footprint fields set from the robot
  double map_update_interval_s = 1.0;  ///< explore_slam's map period after new keyframes, s
  double map_resolution_m = 0.05;      ///< explore_slam's /map cell, m
  double goal_timeout_s = 120.0;   ///< the decision node cancels a goal after this, sim s
  double map_wait_s = 1.5;         ///< after a goal, stand this long (a newer map scores it), sim s
  /// A map reaches the navigator at the first scan this long after it was built, as
  /// explore_nav in lockstep applies /map (nav.yaml map_latency_s), sim s.
  double map_latency_s = 0.25;
};

/// How one goal went, as the decision node sees it.
struct NavOutcome {
  std::string status;    ///< "succeeded", "failed" or "collision"
  std::string reason;    ///< move_base's text (abort reason) or "timed out"
  double length_m = 0.0;      ///< distance driven by odometry, m
  double rotation_rad = 0.0;  ///< absolute angle turned by odometry, rad
  double duration_s = 0.0;    ///< sim time from goal to result, s
  std::vector<Eigen::Vector2d> trajectory;  ///< robot in the map frame at each scan, m
};

/// Counters and wall time per stage since construction (for benchmarks), seconds.
struct EnvStats {
  int64_t scans = 0;
  int64_t control_cycles = 0;
  int64_t maps = 0;
  int64_t goals = 0;
  double physics_s = 0.0;    ///< simulator steps (motion, contacts, lidar)
  double slam_s = 0.0;       ///< Slam::AddScan
  double slam_max_s = 0.0;   ///< the longest single Slam::AddScan
  double map_s = 0.0;        ///< Slam::BuildMap and the costmap's static layer
  double scan_layer_s = 0.0; ///< the costmap's scan obstacle layer
  double control_s = 0.0;    ///< Navigator::Cycle (A* replanning and TEB)
};

class ExploreEnv {
 public:
  /// Throws grid::WorldError / std::invalid_argument for an unusable world or options.
  ExploreEnv(grid::World world, ExploreEnvOptions options);

  /// A new episode: the robot at a start pose at rest (sim::Simulator::Reset), the SLAM and the
  /// navigator cleared, stepped until the first map exists. Returns the ground-truth start pose
  /// (world frame). Throws sim::ResetError for an unusable fixed pose.
  Pose2 Reset(sim::StartMode mode, const Pose2& pose = {}, int64_t seed = -1);

  /// Drives to goal (map frame: x, y in metres, yaw in radians) until the goal ends.
  NavOutcome Navigate(const Pose2& goal);

  /// The map the decision node observes (after Reset the first; after Navigate the one that
  /// scores the goal: the first within map_wait_s after its result, else the latest before),
  /// the robot pose map -> base_link, and the sim time.
  const grid::GridMap& map() const { return observed_map_; }
  Pose2 pose() const;
  double time_s() const { return sim_.time_s(); }

  const sim::Simulator& simulator() const { return sim_; }
  const slam::Slam& slam() const { return slam_; }
  const nav::Navigator& navigator() const { return navigator_; }
  const EnvStats& stats() const { return stats_; }
  const ExploreEnvOptions& options() const { return options_; }

 private:
  /// One physics step; on a scan: SLAM, map, control. Returns true on a scan.
  bool Step();
  void OnScan();

  ExploreEnvOptions options_;
  sim::Simulator sim_;
  slam::Slam slam_;
  nav::Navigator navigator_;
  grid::GridMap map_;           // the latest, as /map and the navigator's
  grid::GridMap observed_map_;  // see map()
  bool nav_map_pending_ = false;  // map_ is not yet the navigator's (map_latency_s)
  bool has_map_ = false, dirty_ = false;
  double last_map_s_ = 0.0;
  int64_t map_seq_ = 0;
  // The goal in progress (valid while navigator_.active()).
  nav::CycleResult last_cycle_;
  bool bumped_ = false;  // contact since the last control cycle
  bool recording_ = false;
  Pose2 odom_prev_;
  NavOutcome outcome_;
  EnvStats stats_;
};

/// Options with the footprint and lidar mount of the robot applied (what the nodes do) and the
/// planners' wall-clock budgets off (their iteration limits bound them), for determinism.
ExploreEnvOptions WithRobot(ExploreEnvOptions options);

}  // namespace explore::env
