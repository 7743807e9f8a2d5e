#pragma once
// Options of the TEB local planner (config/nav.yaml, `teb:`). Defaults: the thesis's values
// (max_vel_x 1.0, max_vel_y 1.0, max_vel_theta 3.1, acc_lim_x 0.8, acc_lim_y 0.7,
// acc_lim_theta 1.3, min_obstacle_dist 0.2, inflation_dist 0.5, dt_ref 0.3).

namespace explore::nav::teb {

struct TebOptions {
  // Kinematics and limits, robot frame.
  bool holonomic = true;              ///< false: differential drive (no lateral velocity)
  double max_vel_x_mps = 1.0;         ///< forward speed cap [0, inf)
  double max_vel_x_backwards_mps = 1.0;  ///< backward speed cap [0, inf)
  double max_vel_y_mps = 1.0;         ///< lateral speed cap (holonomic only) [0, inf)
  double max_speed_mps = 1.0;         ///< cap on sqrt(vx^2 + vy^2), so x and y caps do not add up
  double max_vel_theta_radps = 3.1;   ///< turn rate cap [0, inf)
  double acc_lim_x_mps2 = 0.8;        ///< [0, inf)
  double acc_lim_y_mps2 = 0.7;        ///< [0, inf)
  double acc_lim_theta_radps2 = 1.3;  ///< [0, inf)
  // Band.
  double dt_ref_s = 0.3;              ///< desired time between band poses (0, inf)
  double dt_hysteresis_s = 0.1;       ///< resize when a step leaves dt_ref +- this [0, dt_ref)
  int min_samples = 3;                ///< fewest band poses [2, max_samples]
  int max_samples = 60;               ///< most band poses
  double horizon_m = 3.0;             ///< band covers the global path this far ahead (0, inf)
  double progress_window_m = 0.6;     ///< a pose follows path segments this near its progress
  // Obstacles: the footprint as circles on the robot's x axis (centres and radius in metres);
  // the defaults cover the default 0.22 x 0.18 m hull, as nav::ApplyFootprint sets them.
  double footprint_circle_offset_m = 0.055;   ///< circles at x = +-offset (0: one circle)
  double footprint_circle_radius_m = 0.1055;  ///< radius of each circle
  double min_obstacle_dist_m = 0.2;   ///< footprint-to-obstacle distance to keep [0, inf)
  double inflation_dist_m = 0.5;      ///< soft extra clearance beyond min_obstacle_dist [0, inf)
  // Weights of the cost terms (see terms/*.hpp for each formula).
  double weight_path = 2.0;
  double weight_obstacle = 100.0;
  double weight_inflation = 0.5;
  double weight_velocity = 50.0;
  double weight_acceleration = 5.0;
  double weight_time = 1.0;
  double weight_kinematics_nh = 1000.0;   ///< differential drive: stay on arcs
  double weight_kinematics_forward = 5.0; ///< differential drive: prefer driving forward
  double penalty_epsilon = 0.05;      ///< safety margin inside each bound (teb's penalty_epsilon)
  // Solver.
  int max_iterations = 8;             ///< Ceres iterations per control cycle [1, inf)
  double time_budget_s = 0.008;       ///< solver wall time per cycle, 0 = iterations only [0, inf)
  int collision_check_poses = 5;      ///< band poses checked for collision before a command
  double control_lookahead_s = 0.2;   ///< the command follows the band over at least this time
  // Goal.
  double xy_goal_tolerance_m = 0.2;   ///< [0, inf)
  double yaw_goal_tolerance_rad = 0.2;  ///< [0, pi]
  double goal_max_speed_mps = 0.15;   ///< arrived only below this speed [0, inf)
};

}  // namespace explore::nav::teb
