#pragma once
// Reading a node's private parameters into option structs, with unknown keys reported: every
// key in config/*.yaml must match a field (a misspelt key is an error, not silently ignored).

#include <ros/ros.h>

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "explore/sim/robot_model.hpp"

namespace explore::ros_bridge {

/// Reads private parameters into option fields and remembers every key it read, so keys that
/// match no field can be reported (config/slam.yaml: an unknown key is an error).
class ParamReader {
 public:
  explicit ParamReader(const ros::NodeHandle& pnh) : pnh_(pnh) {}
  template <typename T>
  void Read(const std::string& key, T* value) {
    used_.insert(pnh_.resolveName(key));
    pnh_.param(key, *value, *value);
  }
  /// Parameters under the node's namespace that nothing read.
  std::vector<std::string> Unused() const {
    std::vector<std::string> names, unused;
    ros::param::getParamNames(names);
    const std::string prefix = pnh_.getNamespace() + "/";
    for (const auto& n : names) {
      if (n.rfind(prefix, 0) == 0 && !used_.count(n)) unused.push_back(n);
    }
    return unused;
  }
  /// Throws std::runtime_error naming every parameter nothing read (config: where they belong).
  void RequireAllUsed(const std::string& config) const {
    const std::vector<std::string> unused = Unused();
    if (unused.empty()) return;
    std::string list;
    for (const auto& u : unused) list += " " + u;
    throw std::runtime_error("unknown parameters (see " + config + "):" + list);
  }

 private:
  ros::NodeHandle pnh_;
  std::set<std::string> used_;
};

/// The robot's geometry and lidar from the /robot namespace (config/robot.yaml, loaded by
/// launch/robot.launch): the one source the simulator, SLAM and navigation share.
inline sim::RobotModel ReadRobotModel(const ros::NodeHandle& nh) {
  sim::RobotModel m;
  auto& f = m.footprint;
  nh.param("robot/footprint/length_m", f.length_m, f.length_m);
  nh.param("robot/footprint/width_m", f.width_m, f.width_m);
  nh.param("robot/footprint/bumper_offset_m", f.bumper_offset_m, f.bumper_offset_m);
  nh.param("robot/footprint/bumper_width_m", f.bumper_width_m, f.bumper_width_m);
  auto& l = m.lidar;
  nh.param("robot/lidar/mount_x_m", l.mount_x_m, l.mount_x_m);
  nh.param("robot/lidar/mount_y_m", l.mount_y_m, l.mount_y_m);
  nh.param("robot/lidar/mount_z_m", l.mount_z_m, l.mount_z_m);
  nh.param("robot/lidar/mount_yaw_rad", l.mount_yaw_rad, l.mount_yaw_rad);
  nh.param("robot/lidar/num_beams", l.num_beams, l.num_beams);
  nh.param("robot/lidar/fov_rad", l.fov_rad, l.fov_rad);
  nh.param("robot/lidar/min_range_m", l.min_range_m, l.min_range_m);
  nh.param("robot/lidar/max_range_m", l.max_range_m, l.max_range_m);
  nh.param("robot/lidar/rate_hz", l.rate_hz, l.rate_hz);
  nh.param("robot/lidar/range_noise_stddev_m", l.range_noise_stddev_m, l.range_noise_stddev_m);
  return m;
}

}  // namespace explore::ros_bridge

/// Reads prefix + field into s.field, keeping its current value as the default.
#define EXPLORE_READ(reader, prefix, s, field) (reader).Read(std::string(prefix) + #field, &(s).field)
