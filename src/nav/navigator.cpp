#include "explore/nav/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace explore::nav {

void ApplyFootprint(const sim::FootprintOptions& fp, NavigatorOptions* o) {
  // Two circles, each covering one half of the L x W hull corners included: centres at
  // x = +-L/4, radius hypot(L/4, W/2) (the smallest two-circle cover of a rectangle).
  const double quarter_length_m = 0.25 * fp.hull_length_m();
  o->teb.footprint_circle_offset_m = quarter_length_m;
  o->teb.footprint_circle_radius_m = std::hypot(quarter_length_m, 0.5 * fp.hull_width_m());
  // A cell the global planner may cross is one the circles pass with the robot heading along
  // the path, so the two planners agree on what is in collision.
  o->costmap.inscribed_radius_m = o->teb.footprint_circle_radius_m;
}

std::vector<Eigen::Vector2d> ScanEndpoints(const Pose2& laser, const std::vector<float>& ranges_m,
                                           double angle_min_rad, double angle_increment_rad,
                                           double range_min_m, double range_max_m) {
  const double c = std::cos(laser.yaw), s = std::sin(laser.yaw);
  std::vector<Eigen::Vector2d> points;
  points.reserve(ranges_m.size());
  for (size_t i = 0; i < ranges_m.size(); ++i) {
    const float r = ranges_m[i];
    if (!std::isfinite(r) || r < range_min_m || r > range_max_m) continue;
    const double a = angle_min_rad + static_cast<double>(i) * angle_increment_rad;
    const double lx = r * std::cos(a), ly = r * std::sin(a);
    points.emplace_back(laser.x + c * lx - s * ly, laser.y + s * lx + c * ly);
  }
  return points;
}

void WithoutWallClockBudgets(NavigatorOptions* o) {
  o->teb.time_budget_s = 0.0;
  o->astar.time_budget_s = 0.0;
}

void Validate(const NavigatorOptions& o) {
  if (o.global_planner != "astar" && o.global_planner != "ompl") {
    throw std::invalid_argument("global_planner must be astar or ompl, not " + o.global_planner);
  }
  if (!(o.goal_beyond_map_m >= 0.0)) throw std::invalid_argument("goal_beyond_map_m must be >= 0");
  if (!(o.contact_memory_s >= 0.0)) throw std::invalid_argument("contact_memory_s must be >= 0");
  if (!(o.explored_goal_radius_m >= 0.0)) {
    throw std::invalid_argument("explored_goal_radius_m must be >= 0");
  }
  if (!(o.obstacle_range_m > 0.0)) throw std::invalid_argument("obstacle_range_m must be > 0");
  if (!(o.oscillation_timeout_s >= 0.0)) {
    throw std::invalid_argument("oscillation_timeout_s must be >= 0");
  }
  if (!(o.escape_speed_mps >= 0.0)) throw std::invalid_argument("escape_speed_mps must be >= 0");
  if (!(o.bump_backoff_m >= 0.0)) throw std::invalid_argument("bump_backoff_m must be >= 0");
  if (!(o.oscillation_distance_m > 0.0)) {
    throw std::invalid_argument("oscillation_distance_m must be > 0");
  }
  if (!(o.detour_factor >= 0.0)) throw std::invalid_argument("detour_factor must be >= 0");
  if (!(o.detour_slack_m >= 0.0)) throw std::invalid_argument("detour_slack_m must be >= 0");
}

Navigator::Navigator(NavigatorOptions options)
    : options_(std::move(options)),
      costmap_(options_.costmap),
      astar_(options_.astar),
      teb_(options_.teb) {
  Validate(options_);
}

void Navigator::SetMap(const grid::GridMap& map) {
  map_ = map;
  has_map_ = true;
  if (goal_) goal_->new_map = true;
  UpdateCostmap();
}

void Navigator::UpdateCostmap() {
  if (!goal_) {
    costmap_.SetMap(map_);
    return;
  }
  // A goal past the map's edge (a SLAM map that has not grown there yet): unknown space up to
  // it, which the planner crosses at unknown_cost. Too far is left to fail as out of map.
  const double gx = goal_->pose.x, gy = goal_->pose.y;
  const double dx = std::max({map_.origin_x_m - gx, gx - (map_.origin_x_m + map_.width * map_.resolution_m), 0.0});
  const double dy = std::max({map_.origin_y_m - gy, gy - (map_.origin_y_m + map_.height * map_.resolution_m), 0.0});
  const bool cover = std::hypot(dx, dy) <= options_.goal_beyond_map_m;
  costmap_.SetMap(cover ? grid::GrowToCover(map_, gx, gy) : map_);
}

void Navigator::SetScan(const Pose2& laser_in_map, const std::vector<float>& ranges_m,
                        double angle_min_rad, double angle_increment_rad, double range_min_m,
                        double range_max_m) {
  if (!options_.use_scan_obstacles || !has_map_) return;
  scan_points_ = ScanEndpoints(laser_in_map, ranges_m, angle_min_rad, angle_increment_rad,
                               range_min_m, std::min(range_max_m, options_.obstacle_range_m));
  UpdateObstacles();
}

void Navigator::UpdateObstacles() {
  if (contacts_.empty()) {
    costmap_.SetScanObstacles(scan_points_);
    return;
  }
  std::vector<Eigen::Vector2d> points = scan_points_;
  for (const Contact& c : contacts_) points.push_back(c.point);
  costmap_.SetScanObstacles(points);
}

void Navigator::ForgetContacts() {
  if (contacts_.empty()) return;
  contacts_.clear();
  if (has_map_) UpdateObstacles();
}

void Navigator::SetGoal(const Pose2& goal, double now_s) {
  ActiveGoal g;
  g.pose = goal;
  g.start_s = g.progress_s = now_s;
  goal_ = g;
  teb_.Reset();
  if (has_map_) UpdateCostmap();
}

const std::vector<Eigen::Vector2d>& Navigator::global_path() const {
  return goal_ ? goal_->path : no_path_;
}

CycleResult Navigator::Abort(const std::string& reason) {
  goal_.reset();
  CycleResult r;
  r.state = GoalState::kAborted;
  r.message = reason;
  return r;
}

double Navigator::RemainingPathLength(const Pose2& robot) const {
  const auto& path = goal_->path;
  if (path.size() < 2) return std::hypot(goal_->pose.x - robot.x, goal_->pose.y - robot.y);
  const Eigen::Vector2d r(robot.x, robot.y);
  size_t nearest = 0;
  double best = 1e18;
  for (size_t i = 0; i < path.size(); ++i) {
    const double d = (path[i] - r).squaredNorm();
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  double length = std::sqrt(best);
  for (size_t i = nearest + 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
  return length;
}

Twist2 EscapeCommand(const Pose2& robot, const teb::DistanceField& field, double speed_mps,
                     bool holonomic) {
  // Central differences of the distance field over one cell: the way out of the obstacle.
  const double h = field.resolution_m;
  const double gx = field.At(robot.x + h, robot.y) - field.At(robot.x - h, robot.y);
  const double gy = field.At(robot.x, robot.y + h) - field.At(robot.x, robot.y - h);
  const double norm = std::hypot(gx, gy);
  Twist2 cmd;
  if (norm < 1e-9) return cmd;
  const double c = std::cos(robot.yaw), s = std::sin(robot.yaw);
  const double wx = speed_mps * gx / norm, wy = speed_mps * gy / norm;
  cmd.vx = c * wx + s * wy;
  cmd.vy = holonomic ? -s * wx + c * wy : 0.0;
  return cmd;
}

bool Navigator::Replan(const Pose2& robot, double now_s, CycleResult* result) {
  const Eigen::Vector2d start(robot.x, robot.y), goal(goal_->pose.x, goal_->pose.y);
  const bool ompl = options_.global_planner == "ompl";
  auto plan_now = [&] {
    return ompl ? PlanWithOmpl(costmap_, start, goal, options_.ompl)
                : astar_.Plan(costmap_, start, goal);
  };
  PlanResult plan = plan_now();
  // A mark steers plans around a touch, but it must not seal the only way: in a passage about
  // the hull's width it does. With no plan, the marks go and the planner tries again (as
  // move_base's recovery clears its costmap). A timeout is no such case.
  if (!plan.ok() && plan.status != PlanStatus::kTimedOut && !contacts_.empty()) {
    ForgetContacts();
    plan = plan_now();
  }
  goal_->last_plan_s = now_s;
  if (!plan.ok()) {
    *result = Abort(ToString(plan.status));
    return false;
  }
  goal_->path = ompl ? ResamplePolyline(plan.path_m, options_.smoother.resample_step_m)
                     : SmoothPath(costmap_, plan.cells, options_.smoother);
  if (plan.goal_moved && !goal_->path.empty()) {
    // The goal cell was blocked: aim for the reachable cell the planner chose instead.
    goal_->pose.x = goal_->path.back().x();
    goal_->pose.y = goal_->path.back().y();
  }
  // Progress is measured along the current plan: a wall the map grew across the old one makes
  // the way longer, which is no lack of progress (plans through unknown space do this often).
  // The no-progress clock keeps running, so a robot that stands still is still stuck.
  const double remaining = RemainingPathLength(robot);
  goal_->best_remaining_m = std::max(goal_->best_remaining_m, remaining);
  if (!goal_->first_plan_m) goal_->first_plan_m = remaining;
  result->replanned = true;
  return true;
}

CycleResult Navigator::Cycle(double now_s, const Pose2& robot, const Twist2& velocity,
                             bool bumped) {
  CycleResult result;
  if (!goal_ || !has_map_) return result;
  result.state = GoalState::kActive;
  // Marks expire; one from the future is from a clock that restarted.
  const size_t n_contacts = contacts_.size();
  contacts_.erase(std::remove_if(contacts_.begin(), contacts_.end(),
                                 [&](const Contact& c) {
                                   return now_s < c.time_s ||
                                          now_s - c.time_s > options_.contact_memory_s;
                                 }),
                  contacts_.end());
  if (contacts_.size() != n_contacts) UpdateObstacles();
  // Contact present when the goal arrives (the last goal ended against a wall) is no new
  // collision: the robot may back away from it. Contact once it has cleared is one.
  if (goal_->first_cycle) {
    goal_->contact_at_start = bumped;
    // The last goal ended driving into something: first back away from it.
    const double speed = bump_cmd_ ? std::hypot(bump_cmd_->vx, bump_cmd_->vy) : 0.0;
    if (speed > 1e-3 && options_.bump_backoff_m > 0.0 && options_.escape_speed_mps > 0.0) {
      goal_->backoff_until_s = now_s + options_.bump_backoff_m / options_.escape_speed_mps;
      const double k = -options_.escape_speed_mps / speed;
      goal_->backoff_cmd = Twist2{k * bump_cmd_->vx, k * bump_cmd_->vy, 0.0};
    }
    bump_cmd_.reset();
  }
  goal_->first_cycle = false;
  const Eigen::Vector2d here(robot.x, robot.y);
  if (goal_->last_xy) goal_->driven_m += (here - *goal_->last_xy).norm();
  goal_->last_xy = here;
  if (now_s < goal_->backoff_until_s) {
    result.cmd = goal_->backoff_cmd;
    last_cmd_ = result.cmd;
    return result;  // contact while backing off is the old one
  }
  goal_->contact_at_start = goal_->contact_at_start && bumped;
  goal_->bumped = goal_->bumped || (bumped && !goal_->contact_at_start);
  if (options_.abort_on_bumper && goal_->bumped) {
    bump_cmd_ = last_cmd_;
    const double speed = std::hypot(last_cmd_.vx, last_cmd_.vy);
    if (options_.contact_memory_s > 0.0 && speed > 1e-3) {
      // The hull touched ahead of the centre along the motion (body frame to map frame).
      const double k = options_.costmap.inscribed_radius_m / speed;
      const Pose2 touched = Compose(robot, Pose2{k * last_cmd_.vx, k * last_cmd_.vy, 0.0});
      contacts_.push_back({{touched.x, touched.y}, now_s});
      UpdateObstacles();
    }
    return Abort("collision");
  }
  if (options_.goal_timeout_s > 0.0 && now_s - goal_->start_s > options_.goal_timeout_s) {
    return Abort("timed_out");
  }
  if (options_.detour_factor > 0.0 && goal_->first_plan_m &&
      goal_->driven_m > options_.detour_factor * *goal_->first_plan_m + options_.detour_slack_m) {
    return Abort("detour");
  }
  if (options_.explored_goal_radius_m > 0.0 && goal_->new_map) {
    goal_->new_map = false;
    if (grid::TargetExplored(map_, goal_->pose.x, goal_->pose.y, options_.explored_goal_radius_m,
                             options_.costmap.occupied_threshold)) {
      goal_.reset();
      result.state = GoalState::kSucceeded;
      result.message = "target explored";
      return result;
    }
  }
  const bool replan_due = goal_->path.empty() || !goal_->last_plan_s ||
                          now_s < *goal_->last_plan_s ||
                          now_s - *goal_->last_plan_s >= options_.replan_period_s;
  if (replan_due && !Replan(robot, now_s, &result)) return result;

  const teb::DistanceField field(costmap_.distance_field().data(), costmap_.width(),
                                 costmap_.height(), costmap_.resolution_m(),
                                 costmap_.origin_x_m(), costmap_.origin_y_m());
  const teb::TebResult r = teb_.Plan(robot, velocity, goal_->path, goal_->pose, field);
  if (r.status == teb::TebStatus::kGoalReached) {
    char text[160];
    std::snprintf(text, sizeof(text), "goal reached at (%.3f, %.3f), %.3f m off, %.2f m/s",
                  robot.x, robot.y, std::hypot(goal_->pose.x - robot.x, goal_->pose.y - robot.y),
                  std::hypot(velocity.vx, velocity.vy));
    goal_.reset();
    result.state = GoalState::kSucceeded;
    result.message = text;
    return result;
  }
  if (r.status != teb::TebStatus::kOk) {
    if (!goal_->blocked_since_s) goal_->blocked_since_s = now_s;
    if (now_s - *goal_->blocked_since_s > options_.collision_abort_s) {
      // "blocked": the local plan's first poses stay in collision. Only bumper contact is
      // reported as "collision".
      return Abort(r.status == teb::TebStatus::kNoPath ? "no_path" : "blocked");
    }
    teb_.Reset();
    goal_->last_plan_s.reset();  // replan next cycle
    // Standing still in contact frees nothing: step away from the obstacle first.
    if (teb_.Clearance(robot, field) < 0.0) {
      result.cmd = EscapeCommand(robot, field, options_.escape_speed_mps, options_.teb.holonomic);
    }
    return result;  // otherwise a zero command this cycle
  }
  goal_->blocked_since_s.reset();
  // Progress is the path length still to go: in a maze the straight-line distance to the goal
  // can grow for a long time on the right way there.
  const double remaining = RemainingPathLength(robot);
  const double no_progress_s = now_s - goal_->progress_s;
  if (remaining < goal_->best_remaining_m - options_.stuck_min_progress_m) {
    goal_->best_remaining_m = remaining;
    goal_->progress_s = now_s;
    goal_->band_reset = false;
  } else if (no_progress_s > options_.stuck_timeout_s) {
    return Abort("stuck");
  } else if (no_progress_s > options_.stuck_timeout_s / 3 && !goal_->band_reset) {
    // Recovery before giving up: the band may sit in a local minimum; restart it from the path.
    teb_.Reset();
    goal_->band_reset = true;
  }
  // Oscillation: plans that keep changing can each show progress while the robot goes back
  // and forth, so it must also get oscillation_distance_m away from where it was.
  if (options_.oscillation_timeout_s > 0.0) {
    if (!goal_->anchor_s || (here - goal_->anchor).norm() > options_.oscillation_distance_m) {
      goal_->anchor = here;
      goal_->anchor_s = now_s;
    } else if (now_s - *goal_->anchor_s > options_.oscillation_timeout_s) {
      return Abort("oscillation");
    }
  }
  result.cmd = r.cmd;
  last_cmd_ = result.cmd;
  return result;
}

}  // namespace explore::nav
