#include "explore/env/explore_env.hpp"

#include <cmath>

#include "explore/common/scoped_timer.hpp"

namespace explore::env {

ExploreEnvOptions WithRobot(ExploreEnvOptions o) {
  nav::ApplyFootprint(o.sim.robot.footprint, &o.nav);
  const sim::LidarOptions& lidar = o.sim.robot.lidar;
  o.slam.sensor_pose = {lidar.mount_x_m, lidar.mount_y_m, lidar.mount_yaw_rad};
  // Deterministic whatever the machine's load.
  nav::WithoutWallClockBudgets(&o.nav);
  return o;
}

ExploreEnv::ExploreEnv(grid::World world, ExploreEnvOptions options)
    : options_(WithRobot(std::move(options))),
      sim_(std::move(world), options_.sim),
      slam_(options_.slam),
      navigator_(options_.nav) {}

Pose2 ExploreEnv::pose() const { return Compose(slam_.MapToOdom(), sim_.odom_pose()); }

Pose2 ExploreEnv::Reset(sim::StartMode mode, const Pose2& pose, int64_t seed) {
  const Pose2 start = sim_.Reset(mode, pose, seed);
  slam_.Reset();
  navigator_.Cancel();
  navigator_.ForgetContacts();
  has_map_ = dirty_ = recording_ = bumped_ = false;
  // As the decision node: the first map of the new episode (the first scan is a keyframe);
  // and as explore_nav holds sim time from map_wait_s after a reset until the first goal.
  const double t_reset = sim_.time_s();
  while (!has_map_) Step();
  observed_map_ = map_;
  for (bool past = false; !past;) {
    past = Step() && sim_.last_scan().stamp_s > t_reset + options_.map_wait_s;
  }
  return start;
}

bool ExploreEnv::Step() {
  bool scanned = false;
  {
    ScopedTimer timer(&stats_.physics_s);
    scanned = sim_.Step();
  }
  bumped_ = bumped_ || sim_.bumper().any();
  if (recording_) {
    const Pose2& odom = sim_.odom_pose();
    outcome_.length_m += std::hypot(odom.x - odom_prev_.x, odom.y - odom_prev_.y);
    outcome_.rotation_rad += std::abs(NormalizeAngle(odom.yaw - odom_prev_.yaw));
    odom_prev_ = odom;
  }
  if (scanned) OnScan();
  return scanned;
}

void ExploreEnv::OnScan() {
  // The beam geometry as a sensor_msgs/LaserScan carries it (float32): the SLAM and the
  // navigator then see the numbers that explore_slam and explore_nav see.
  sim::LaserScan scan = sim_.last_scan();
  scan.angle_min_rad = static_cast<float>(scan.angle_min_rad);
  scan.angle_increment_rad = static_cast<float>(scan.angle_increment_rad);
  scan.range_min_m = static_cast<float>(scan.range_min_m);
  scan.range_max_m = static_cast<float>(scan.range_max_m);
  const double now = scan.stamp_s;
  ++stats_.scans;
  {
    ScopedTimer timer(&stats_.slam_s, &stats_.slam_max_s);
    const bool keyframe =
        slam_.AddScan(now, sim_.odom_pose(), scan.ranges_m, scan.angle_min_rad,
                      scan.angle_increment_rad, scan.range_min_m, scan.range_max_m);
    dirty_ = dirty_ || keyframe;
  }
  if (dirty_ && (!has_map_ || now - last_map_s_ >= options_.map_update_interval_s)) {
    ScopedTimer timer(&stats_.map_s);
    map_ = slam_.BuildMap(options_.map_resolution_m);
    nav_map_pending_ = true;
    has_map_ = true;
    dirty_ = false;
    last_map_s_ = now;
    ++map_seq_;
    ++stats_.maps;
  }
  if (nav_map_pending_ && now >= last_map_s_ + options_.map_latency_s - 1e-9) {
    navigator_.SetMap(map_);
    nav_map_pending_ = false;
  }
  const Pose2 robot = pose();
  {
    ScopedTimer timer(&stats_.scan_layer_s);
    navigator_.SetScan(Compose(robot, options_.slam.sensor_pose), scan.ranges_m,
                       scan.angle_min_rad, scan.angle_increment_rad, scan.range_min_m,
                       scan.range_max_m);
  }
  if (!navigator_.active()) return;
  {
    ScopedTimer timer(&stats_.control_s);
    last_cycle_ = navigator_.Cycle(now, robot, sim_.velocity(), bumped_);
  }
  bumped_ = false;
  ++stats_.control_cycles;
  sim_.SetCommand(last_cycle_.state == nav::GoalState::kActive ? last_cycle_.cmd : Twist2{});
  if (recording_) outcome_.trajectory.emplace_back(robot.x, robot.y);
}

NavOutcome ExploreEnv::Navigate(const Pose2& goal) {
  ++stats_.goals;
  outcome_ = NavOutcome{};
  const double t0 = sim_.time_s();
  navigator_.SetGoal(goal, t0);
  last_cycle_ = nav::CycleResult{};
  last_cycle_.state = nav::GoalState::kActive;
  bumped_ = false;
  bool bumped_during = false;
  odom_prev_ = sim_.odom_pose();
  recording_ = true;
  const Pose2 start = pose();
  outcome_.trajectory.emplace_back(start.x, start.y);
  bool timed_out = false;
  while (last_cycle_.state == nav::GoalState::kActive) {
    Step();
    bumped_during = bumped_during || sim_.bumper().any();
    if (sim_.time_s() - t0 > options_.goal_timeout_s) {
      navigator_.Cancel();
      timed_out = true;
      break;
    }
  }
  recording_ = false;
  sim_.SetCommand(Twist2{});
  NavOutcome out = std::move(outcome_);
  observed_map_ = map_;  // the latest before the result, unless a newer one comes in time
  out.duration_s = sim_.time_s() - t0;
  if (timed_out) {
    out.status = "failed";
    out.reason = "timed out";
  } else if (last_cycle_.state == nav::GoalState::kSucceeded) {
    out.status = "succeeded";
    out.reason = last_cycle_.message;
  } else {
    const bool collision = last_cycle_.message.find("collision") != std::string::npos;
    out.status = collision || bumped_during ? "collision" : "failed";
    out.reason = "ABORTED: " + last_cycle_.message;
  }
  // As the decision node: the goal is scored on the first map within map_wait_s after the
  // result, else on the latest before it; and as explore_nav holding sim time between goals,
  // the robot stands until the first scan after that window, when the next goal may start.
  const int64_t seq = map_seq_;
  const double t_end = sim_.time_s();
  for (bool scored = false;;) {
    const bool scanned = Step();
    if (!scored && map_seq_ != seq && last_map_s_ <= t_end + options_.map_wait_s) {
      observed_map_ = map_;
      scored = true;
    }
    if (scanned && sim_.last_scan().stamp_s > t_end + options_.map_wait_s) break;
  }
  return out;
}

}  // namespace explore::env
