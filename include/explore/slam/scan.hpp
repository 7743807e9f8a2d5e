#pragma once
// Laser scans as the SLAM core receives them, and their preprocessing into 2D points.

#include <vector>

#include <Eigen/Core>

#include "explore/grid/geometry.hpp"

namespace explore::slam {

/// One planar laser scan in the sensor frame, in sensor_msgs/LaserScan conventions (REP 117:
/// +inf means no return, -inf too close, NaN an invalid reading).
struct LaserScan {
  double stamp_s = 0.0;              ///< acquisition time, seconds
  double angle_min_rad = 0.0;        ///< bearing of the first beam, radians
  double angle_increment_rad = 0.0;  ///< bearing step between consecutive beams, radians
  double range_min_m = 0.0;          ///< shortest valid reading of the sensor, metres
  double range_max_m = 0.0;          ///< longest valid reading; longer ones mean "no return", metres
  std::vector<float> ranges_m;       ///< one reading per beam, metres
};

/// Which readings become matching points and which only clear free space.
struct ScanPreprocessOptions {
  /// Readings shorter than this (or than the sensor's range_min_m) are dropped, metres.
  double min_range_m = 0.1;
  /// Returns farther than this are not trusted as endpoints: they only clear free space, like
  /// no-return beams, metres.
  double max_range_m = 30.0;
  /// How far no-return and too-long beams clear free space, metres (capped at max_range_m):
  /// a beam that saw nothing says little about space far away (glass, dark surfaces).
  double miss_range_m = 5.0;
  /// Keep every n-th beam (1 keeps all).
  int decimation = 1;
};

/// A preprocessed scan in the robot (base) frame.
struct PointScan {
  Eigen::Vector2f origin_m = Eigen::Vector2f::Zero();  ///< sensor position, metres
  std::vector<Eigen::Vector2f> points_m;  ///< endpoints of beams that hit something, metres
  /// Far ends of no-return (or too long) beams, at miss_range_m: free space, no endpoint.
  std::vector<Eigen::Vector2f> misses_m;
};

/// Splits the readings of scan into hit points and free-space misses, in the robot frame given
/// the sensor's mounting pose sensor_in_base (metres, radians). NaN, -inf and too-short readings
/// are dropped; +inf, readings at or beyond the sensor's range_max_m and readings beyond
/// options.max_range_m become misses.
PointScan PreprocessScan(const LaserScan& scan, const Pose2& sensor_in_base,
                         const ScanPreprocessOptions& options);

/// Points merged so that at most one (their mean) remains per square cell of cell_size_m;
/// the output holds the cells in the order of their first point. Thins dense returns near the
/// sensor.
std::vector<Eigen::Vector2f> VoxelFilter(const std::vector<Eigen::Vector2f>& points_m,
                                         double cell_size_m);

/// points_m transformed by pose (metres, radians).
std::vector<Eigen::Vector2f> TransformPoints(const std::vector<Eigen::Vector2f>& points_m,
                                             const Pose2& pose);

}  // namespace explore::slam
