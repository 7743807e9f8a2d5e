#pragma once
// Goal following, ROS-free: global plans on the costmap (A* or OMPL) replanned periodically,
// TEB control along them, and the rules that end a goal (reached, no path, collision, stuck,
// timed out). explore_nav drives it from messages behind move_base; the in-process
// environment (src/env) drives it from the simulator directly, so both fail the same way.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/grid/grid_map.hpp"
#include "explore/nav/astar_planner.hpp"
#include "explore/nav/costmap.hpp"
#include "explore/nav/ompl_planner.hpp"
#include "explore/nav/path_smoother.hpp"
#include "explore/nav/teb/teb_planner.hpp"
#include "explore/sim/robot_model.hpp"

namespace explore::nav {

/// Everything config/nav.yaml sets for the core (keys equal the fields; times in the clock
/// the caller passes to Cycle: ROS time in the node, sim time in the environment).
struct NavigatorOptions {
  CostmapOptions costmap;
  AStarOptions astar;
  teb::TebOptions teb;
  PathSmootherOptions smoother;
  OmplOptions ompl;
  std::string global_planner = "astar";  ///< "astar" (exact) or "ompl" (InformedRRT*)
  double replan_period_s = 1.0;          ///< global replanning period while active, s (0, inf)
  double stuck_timeout_s = 15.0;         ///< abort "stuck" if no progress in this long, s
  double stuck_min_progress_m = 0.1;     ///< progress = decrease of the remaining path length, m
  /// Abort "oscillation" when the robot stayed within oscillation_distance_m of one point this
  /// long (move_base's rule), s; 0 = never
  double oscillation_timeout_s = 20.0;
  double oscillation_distance_m = 0.5;   ///< see oscillation_timeout_s, m (0, inf)
  double goal_timeout_s = 120.0;         ///< abort "timed_out" after this long, 0 = never, s
  /// Abort "detour" once the robot has driven more than detour_factor x the goal's first plan
  /// plus detour_slack_m. Plans through unknown space that grow each time the map closes them
  /// show progress along every new plan, so neither stuck nor oscillation ends them, and the
  /// robot can drive a goal's whole time budget towards a goal 3 m away. [0, inf); 0 = never
  double detour_factor = 0.0;
  double detour_slack_m = 10.0;          ///< see detour_factor, m [0, inf)
  double collision_abort_s = 3.0;        ///< abort "blocked" when in collision this long, s
  /// A robot whose footprint overlaps an obstacle backs away from it at this speed, down the
  /// distance field's gradient, instead of standing still, m/s [0, inf); 0 = no escape
  double escape_speed_mps = 0.1;
  /// After a goal ends in a collision, the next goal first backs the robot this far against the
  /// last command (at escape_speed_mps): at rest against the obstacle the bumper reads nothing,
  /// and the map may not show what it touches, m [0, inf); 0 = no back-off
  double bump_backoff_m = 0.1;
  bool abort_on_bumper = true;           ///< abort "collision" on bumper contact
  /// A collision marks the spot the hull touched (the robot's centre plus the inscribed radius
  /// along the command that drove into it) as an obstacle for this long, so later plans go
  /// around what the map lacks (a wall end the SLAM drew short) instead of into it again, as
  /// costmap_2d's bumper layers do. A plan that fails with the marks forgets them all and tries
  /// again: a mark in a passage about the hull's width would seal it. s [0, inf); 0 = never
  double contact_memory_s = 60.0;
  bool use_scan_obstacles = true;        ///< the live scan's endpoints are obstacles too
  /// Scan endpoints farther than this from the laser are not marked (costmap_2d's
  /// obstacle_range): the map holds the far walls, and the local planner looks horizon_m ahead.
  /// Metres, (0, inf).
  double obstacle_range_m = 3.0;
  /// A goal up to this far outside the map is planned to through unknown space (the costmap
  /// grows to cover it); farther ones abort goal_out_of_map, m [0, inf)
  double goal_beyond_map_m = 15.0;
  /// > 0: a goal also succeeds, "target explored", at the first map since the last check that
  /// shows its point known with no frontier cell within this (grid::TargetExplored, obstacles
  /// from costmap.occupied_threshold): an exploration goal's view comes before the robot stands
  /// on it, and explore_lite moves on as soon as the frontiers change. In the navigator, not
  /// the decision node, so both backends stop at the same control cycle. m [0, inf); 0 = every
  /// goal is driven to its end, as the thesis.
  double explored_goal_radius_m = 0.0;
};

/// Body-frame command (m/s) that moves the robot at speed_mps away from the nearest obstacle,
/// down the distance field's gradient at its centre; a differential drive (holonomic false)
/// only backs up or drives on. Zero where the field is flat.
Twist2 EscapeCommand(const Pose2& robot, const teb::DistanceField& field, double speed_mps,
                     bool holonomic);

/// Sets the fields that follow from the robot's hull: the TEB footprint (two circles that cover
/// the hull, corners included) and the costmap's inscribed radius (the circles' radius).
void ApplyFootprint(const sim::FootprintOptions& footprint, NavigatorOptions* options);

/// Turns the planners' wall-clock budgets off (A* and TEB stop on their iteration limits), for
/// results that do not depend on the machine's load: where sim time waits for the controller
/// (the in-process backend, explore_nav in lockstep), a budget protects nothing.
void WithoutWallClockBudgets(NavigatorOptions* options);

/// Endpoints of a scan's valid returns in the map frame, metres: finite ranges within
/// [range_min_m, range_max_m]. laser: the laser's pose in the map frame.
std::vector<Eigen::Vector2d> ScanEndpoints(const Pose2& laser, const std::vector<float>& ranges_m,
                                           double angle_min_rad, double angle_increment_rad,
                                           double range_min_m, double range_max_m);

/// Throws std::invalid_argument naming the field for an unusable option (global_planner).
void Validate(const NavigatorOptions& options);

enum class GoalState {
  kIdle,       ///< no goal
  kActive,     ///< driving; send CycleResult::cmd
  kSucceeded,  ///< reached (TEB at the goal within tolerance, at rest)
  kAborted,    ///< given up; CycleResult::message says why
};

struct CycleResult {
  GoalState state = GoalState::kIdle;
  Twist2 cmd;           ///< body twist to command (zero unless kActive), m/s and rad/s
  /// Why a goal ended: no_path, blocked, collision (bumper contact), stuck, oscillation,
  /// timed_out.
  std::string message;
  bool replanned = false;  ///< a new global path this cycle (to publish)
};

class Navigator {
 public:
  explicit Navigator(NavigatorOptions options);

  /// The static map (SLAM or ground truth); incremental when the geometry is unchanged.
  void SetMap(const grid::GridMap& map);
  /// The live scan (laser pose in the map frame; ranges as in sensor_msgs/LaserScan, metres and
  /// radians): its endpoints within obstacle_range_m become obstacles (unless
  /// !use_scan_obstacles).
  void SetScan(const Pose2& laser_in_map, const std::vector<float>& ranges_m,
               double angle_min_rad, double angle_increment_rad, double range_min_m,
               double range_max_m);
  /// Forgets the collisions' marks (contact_memory_s): a new episode or map frame.
  void ForgetContacts();
  /// Starts a goal (map frame) at time now_s; replaces any active goal.
  void SetGoal(const Pose2& goal, double now_s);
  void Cancel() { goal_.reset(); }
  bool active() const { return goal_.has_value(); }
  bool has_map() const { return has_map_; }

  /// One control cycle. robot: map-frame pose; velocity: measured body twist; bumped: contact
  /// since the last cycle. A goal that ends here is no longer active afterwards.
  CycleResult Cycle(double now_s, const Pose2& robot, const Twist2& velocity, bool bumped);

  const Costmap& costmap() const { return costmap_; }
  const teb::Band& band() const { return teb_.band(); }
  /// The current global path (smoothed), map frame, metres; empty without a goal.
  const std::vector<Eigen::Vector2d>& global_path() const;
  const NavigatorOptions& options() const { return options_; }

 private:
  /// The costmap from map_, grown to cover the active goal when it lies past the map.
  void UpdateCostmap();
  struct ActiveGoal {
    Pose2 pose;
    double start_s = 0.0;
    std::optional<double> last_plan_s;
    double progress_s = 0.0;
    double best_remaining_m = 1e18;  // least remaining length along the current plan
    bool band_reset = false;         // recovery tried since the last progress
    bool bumped = false;
    bool first_cycle = true;
    bool new_map = false;           // a map came since explored_goal_radius_m was checked
    bool contact_at_start = false;  // contact since the goal arrived, not yet cleared
    double backoff_until_s = -1.0;  // backing off the last collision until then
    Twist2 backoff_cmd;
    std::optional<double> blocked_since_s;
    std::optional<double> anchor_s;  // when the robot was last at anchor
    Eigen::Vector2d anchor = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector2d> path;
    std::optional<double> first_plan_m;        // length of the goal's first plan, m
    double driven_m = 0.0;                     // path driven since the goal came, m
    std::optional<Eigen::Vector2d> last_xy;    // the robot at the last cycle
  };

  CycleResult Abort(const std::string& reason);
  /// The costmap's scan layer: the latest scan's endpoints and the live contact marks.
  void UpdateObstacles();
  bool Replan(const Pose2& robot, double now_s, CycleResult* result);
  double RemainingPathLength(const Pose2& robot) const;

  NavigatorOptions options_;
  Costmap costmap_;
  AStarPlanner astar_;
  teb::TebPlanner teb_;
  std::optional<ActiveGoal> goal_;
  bool has_map_ = false;
  Twist2 last_cmd_;                 // the latest command sent
  std::optional<Twist2> bump_cmd_;  // the command that drove into the last collision
  grid::GridMap map_;  // the latest map, so the costmap can grow to a goal beyond it
  std::vector<Eigen::Vector2d> scan_points_;  // the latest scan's obstacle endpoints, map frame
  struct Contact {
    Eigen::Vector2d point;  // map frame, m
    double time_s;
  };
  std::vector<Contact> contacts_;
  std::vector<Eigen::Vector2d> no_path_;
};

}  // namespace explore::nav
