#pragma once

#include <algorithm>
// Geometry and sensor options of the robot. One source: config/robot.yaml, read by the URDF
// xacro, the ROS nodes (as the /robot parameters) and the Python bindings.

namespace explore::sim {

/// Rectangular footprint and bumpers, base_link frame (x forward), metres.
struct FootprintOptions {
  double length_m = 0.16;        ///< footprint extent along x
  double width_m = 0.12;         ///< footprint extent along y
  double bumper_offset_m = 0.11; ///< bumpers at x = +bumper_offset_m and -bumper_offset_m
  double bumper_width_m = 0.18;  ///< bumper extent along y
  /// Extent along x of the rigid hull (body and bumpers), metres: what collides.
  double hull_length_m() const { return std::max(length_m, 2.0 * bumper_offset_m); }
  /// Extent along y of the rigid hull (body and bumpers), metres.
  double hull_width_m() const { return std::max(width_m, bumper_width_m); }
};

/// A planar 2D lidar mounted on the base.
struct LidarOptions {
  double mount_x_m = 0.04;            ///< laser_link origin in base_link
  double mount_y_m = 0.0;
  double mount_z_m = 0.089;
  double mount_yaw_rad = 0.0;
  int num_beams = 720;                ///< beams per scan
  double fov_rad = 6.283185307179586; ///< angular span; 2 pi means a full circle
  double min_range_m = 0.10;          ///< closer returns read -inf (REP 117)
  double max_range_m = 10.0;          ///< farther surfaces read +inf (REP 117)
  double rate_hz = 8.0;               ///< scans per second of simulated time
  double range_noise_stddev_m = 0.01; ///< Gaussian range noise
  /// First beam angle in laser_link, radians.
  double angle_min() const { return -0.5 * fov_rad; }
  /// Angle between beams, radians (full circles do not repeat the first beam).
  double angle_increment() const {
    const bool full = fov_rad >= 6.283185307179586 - 1e-9;
    return num_beams <= 1 ? 0.0 : fov_rad / (full ? num_beams : num_beams - 1);
  }
};

struct RobotModel {
  FootprintOptions footprint;
  LidarOptions lidar;
};

}  // namespace explore::sim
