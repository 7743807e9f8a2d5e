#pragma once
// Conversions between ROS messages and the core's plain types, shared by the thin ROS nodes.

#include <geometry_msgs/Quaternion.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>

#include <cmath>
#include <string>

#include "explore/grid/geometry.hpp"
#include "explore/grid/grid_map.hpp"

namespace explore::ros_bridge {

/// Heading (rad) of a quaternion, for planar use.
inline double YawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

/// The quaternion of a rotation by yaw (rad) about z.
inline geometry_msgs::Quaternion QuaternionOf(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(0.5 * yaw);
  q.w = std::cos(0.5 * yaw);
  return q;
}

/// The planar pose of a transform (metres, radians).
inline Pose2 PoseOf(const geometry_msgs::TransformStamped& tf) {
  return {tf.transform.translation.x, tf.transform.translation.y, YawOf(tf.transform.rotation)};
}

/// A transform parent -> child at stamp from a planar pose.
inline geometry_msgs::TransformStamped TransformOf(const Pose2& pose, const std::string& parent,
                                                   const std::string& child,
                                                   const ros::Time& stamp) {
  geometry_msgs::TransformStamped tf;
  tf.header.stamp = stamp;
  tf.header.frame_id = parent;
  tf.child_frame_id = child;
  tf.transform.translation.x = pose.x;
  tf.transform.translation.y = pose.y;
  tf.transform.rotation = QuaternionOf(pose.yaw);
  return tf;
}

/// A nav_msgs/OccupancyGrid of a GridMap (same cell values and order).
inline nav_msgs::OccupancyGrid ToOccupancyGrid(const grid::GridMap& map, const std::string& frame,
                                               const ros::Time& stamp) {
  nav_msgs::OccupancyGrid grid;
  grid.header.stamp = stamp;
  grid.header.frame_id = frame;
  grid.info.map_load_time = stamp;
  grid.info.resolution = static_cast<float>(map.resolution_m);
  grid.info.width = map.width;
  grid.info.height = map.height;
  grid.info.origin.position.x = map.origin_x_m;
  grid.info.origin.position.y = map.origin_y_m;
  grid.info.origin.orientation.w = 1.0;
  grid.data = map.cells;
  return grid;
}

/// The GridMap of a nav_msgs/OccupancyGrid (origin yaw ignored: our maps are axis-aligned).
inline grid::GridMap FromOccupancyGrid(const nav_msgs::OccupancyGrid& msg) {
  grid::GridMap map;
  map.width = static_cast<int>(msg.info.width);
  map.height = static_cast<int>(msg.info.height);
  map.resolution_m = msg.info.resolution;
  map.origin_x_m = msg.info.origin.position.x;
  map.origin_y_m = msg.info.origin.position.y;
  map.cells.assign(msg.data.begin(), msg.data.end());
  return map;
}

}  // namespace explore::ros_bridge
