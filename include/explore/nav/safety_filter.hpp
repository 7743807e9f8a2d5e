#pragma once
// The last word on every velocity command of a deployed robot: caps, acceleration limits, a
// watchdog on the inputs, a latched emergency stop and slow-down near obstacles seen in the raw
// scan. ROS-free; explore_safety (src/nodes/safety_node.cpp) is its bridge.

#include <Eigen/Core>

#include <string>
#include <vector>

namespace explore::nav {

struct SafetyOptions {
  double max_vel_x_mps = 0.5;         ///< |vx| cap, any planner [m/s]
  double max_vel_y_mps = 0.5;         ///< |vy| cap (0 for a differential drive) [m/s]
  double max_speed_mps = 0.5;         ///< cap on |(vx, vy)|, so diagonals are not faster [m/s]
  double max_vel_theta_radps = 1.5;   ///< |wz| cap [rad/s]
  double acc_lim_x_mps2 = 0.8;        ///< |dvx/dt| cap of the output [m/s^2]
  double acc_lim_y_mps2 = 0.7;        ///< |dvy/dt| cap [m/s^2]
  double acc_lim_theta_radps2 = 1.3;  ///< |dwz/dt| cap [rad/s^2]
  /// An e-stop must bring the robot to rest within this distance: the speed is capped to
  /// v with v * period_s + v^2 / (2 base_decel_mps2) <= estop_stop_distance_m [m].
  double estop_stop_distance_m = 0.15;
  double base_decel_mps2 = 1.6;       ///< braking deceleration of the base at a zero command [m/s^2]
  double period_s = 0.05;             ///< output period (the node's rate) [s]
  double stop_distance_m = 0.15;      ///< no translation towards an obstacle this close to the hull [m]
  double slowdown_distance_m = 0.6;   ///< speed scales linearly to zero from here to stop_distance_m [m]
  double corridor_margin_m = 0.05;    ///< the swept corridor is the hull widened by this each side [m]
  double hull_length_m = 0.22;        ///< footprint extent along x (body and bumpers) [m]
  double hull_width_m = 0.18;         ///< footprint extent along y [m]
  double scan_timeout_s = 0.5;        ///< zero output when the last scan is older [s]
  double odom_timeout_s = 0.5;        ///< zero output when the last odometry is older [s]
  double tf_timeout_s = 0.5;          ///< zero output when the newest odom -> base tf is older [s]
  double cmd_timeout_s = 0.5;         ///< zero output when the last input command is older [s]
};

/// Throws std::invalid_argument naming the first option out of range.
void Validate(const SafetyOptions& o);

/// A velocity in the base frame: vx, vy [m/s], wz [rad/s].
struct Twist2 {
  double vx = 0.0, vy = 0.0, wz = 0.0;
};

/// Why the output is what it is; reasons other than kOk and kSlowed mean a zero command.
enum class SafetyState { kOk, kSlowed, kEstop, kStaleScan, kStaleOdom, kStaleTf, kNoCommand };
const char* ToString(SafetyState state);

class SafetyFilter {
 public:
  explicit SafetyFilter(SafetyOptions options = {});

  /// Scan endpoints in the base frame [m] (finite returns only), stamped [s].
  void SetScan(std::vector<Eigen::Vector2d> points_base_m, double stamp_s);
  void SetOdom(double stamp_s) { odom_s_ = stamp_s; }
  void SetTf(double stamp_s) { tf_s_ = stamp_s; }
  /// The planner's command, received at now_s [s].
  void SetCommand(const Twist2& cmd, double now_s);
  /// Latches the emergency stop; only ClearEstop releases it.
  void RaiseEstop() { estop_ = true; }
  void ClearEstop() { estop_ = false; }
  bool estop() const { return estop_; }

  /// The command to send at now_s [s], dt_s after the previous one: zero when any reason to
  /// stop holds, else the input capped, slowed near obstacles and rate limited.
  Twist2 Update(double now_s, double dt_s);
  SafetyState state() const { return state_; }
  /// Speed cap that keeps an e-stop within estop_stop_distance_m [m/s].
  double estop_speed_cap_mps() const { return estop_cap_mps_; }
  /// Free distance from the hull to the nearest scan point in the corridor swept when
  /// translating along direction (ux, uy) (unit), infinity if none [m].
  double Clearance(double ux, double uy) const;

 private:
  SafetyOptions o_;
  double estop_cap_mps_ = 0.0;
  std::vector<Eigen::Vector2d> scan_;
  double scan_s_ = -1e18, odom_s_ = -1e18, tf_s_ = -1e18, cmd_s_ = -1e18;
  Twist2 cmd_, out_;
  bool estop_ = false;
  SafetyState state_ = SafetyState::kNoCommand;
};

}  // namespace explore::nav
