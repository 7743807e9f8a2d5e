// explore_safety: the ROS bridge of nav::SafetyFilter. Sits between the planner and the base:
// cmd_vel_in (the planner's command) -> caps, e-stop, watchdog, slow-down -> cmd_vel.
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Bool.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <iostream>
#include <optional>
#include <string>

#include "explore/nav/navigator.hpp"
#include "explore/nav/safety_filter.hpp"
#include "param_reader.hpp"
#include "ros_conversions.hpp"

namespace explore {
namespace {

using ros_bridge::ParamReader;
using ros_bridge::PoseOf;

nav::SafetyOptions ReadSafetyOptions(ParamReader& r, const sim::FootprintOptions& fp,
                                     double rate_hz) {
  nav::SafetyOptions o;
  EXPLORE_READ(r, "", o, max_vel_x_mps);
  EXPLORE_READ(r, "", o, max_vel_y_mps);
  EXPLORE_READ(r, "", o, max_speed_mps);
  EXPLORE_READ(r, "", o, max_vel_theta_radps);
  EXPLORE_READ(r, "", o, acc_lim_x_mps2);
  EXPLORE_READ(r, "", o, acc_lim_y_mps2);
  EXPLORE_READ(r, "", o, acc_lim_theta_radps2);
  EXPLORE_READ(r, "", o, estop_stop_distance_m);
  EXPLORE_READ(r, "", o, base_decel_mps2);
  EXPLORE_READ(r, "", o, stop_distance_m);
  EXPLORE_READ(r, "", o, slowdown_distance_m);
  EXPLORE_READ(r, "", o, corridor_margin_m);
  EXPLORE_READ(r, "", o, scan_timeout_s);
  EXPLORE_READ(r, "", o, odom_timeout_s);
  EXPLORE_READ(r, "", o, tf_timeout_s);
  EXPLORE_READ(r, "", o, cmd_timeout_s);
  o.hull_length_m = fp.hull_length_m();
  o.hull_width_m = fp.hull_width_m();
  o.period_s = 1.0 / rate_hz;
  return o;
}

class SafetyNode {
 public:
  SafetyNode() : pnh_("~"), tf_listener_(tf_buffer_) {
    robot_ = ros_bridge::ReadRobotModel(nh_);
    ParamReader r(pnh_);
    r.Read("rate_hz", &rate_hz_);
    r.Read("frames/odom", &odom_frame_);
    r.Read("frames/base", &base_frame_);
    if (!(rate_hz_ > 0.0)) throw std::invalid_argument("explore_safety: rate_hz must be > 0");
    options_ = ReadSafetyOptions(r, robot_.footprint, rate_hz_);
    filter_.emplace(options_);
    r.RequireAllUsed("config/deploy.yaml");

    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    state_pub_ = pnh_.advertise<std_msgs::String>("state", 1, true);
    estop_pub_ = pnh_.advertise<std_msgs::Bool>("estop_active", 1, true);
    cmd_sub_ = nh_.subscribe("cmd_vel_in", 10, &SafetyNode::OnCommand, this);
    scan_sub_ = nh_.subscribe("scan", 5, &SafetyNode::OnScan, this);
    odom_sub_ = nh_.subscribe("odom", 10, &SafetyNode::OnOdom, this);
    estop_sub_ = pnh_.subscribe("estop", 10, &SafetyNode::OnEstop, this);
    clear_srv_ = pnh_.advertiseService("clear_estop", &SafetyNode::OnClear, this);
    PublishEstop();
    timer_ = nh_.createTimer(ros::Duration(1.0 / rate_hz_), &SafetyNode::OnTimer, this);
    ROS_INFO("explore_safety: %.0f Hz, speed cap %.2f m/s (e-stop within %.2f m)", rate_hz_,
             std::min(filter_->estop_speed_cap_mps(), options_.max_speed_mps),
             options_.estop_stop_distance_m);
  }

 private:
  void OnCommand(const geometry_msgs::Twist& msg) {
    filter_->SetCommand({msg.linear.x, msg.linear.y, msg.angular.z}, ros::Time::now().toSec());
  }

  void OnScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    if (!laser_in_base_) {
      try {
        laser_in_base_ =
            PoseOf(tf_buffer_.lookupTransform(base_frame_, msg->header.frame_id, ros::Time(0)));
      } catch (const tf2::TransformException& e) {
        ROS_WARN_THROTTLE(5.0, "explore_safety: no tf %s -> %s yet: %s", base_frame_.c_str(),
                          msg->header.frame_id.c_str(), e.what());
        return;
      }
    }
    filter_->SetScan(nav::ScanEndpoints(*laser_in_base_, msg->ranges, msg->angle_min,
                                        msg->angle_increment, msg->range_min, msg->range_max),
                     msg->header.stamp.toSec());
  }

  void OnOdom(const nav_msgs::Odometry& msg) { filter_->SetOdom(msg.header.stamp.toSec()); }

  void OnEstop(const std_msgs::Bool& msg) {
    // Latched: a false message does not clear it; ~clear_estop does.
    if (msg.data && !filter_->estop()) {
      filter_->RaiseEstop();
      ROS_WARN("explore_safety: EMERGENCY STOP raised");
      PublishEstop();
      OnTimer(ros::TimerEvent());  // stop now, not at the next tick
    }
  }

  bool OnClear(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    const bool was = filter_->estop();
    filter_->ClearEstop();
    PublishEstop();
    res.success = true;
    res.message = was ? "emergency stop cleared" : "no emergency stop was raised";
    ROS_WARN("explore_safety: %s", res.message.c_str());
    return true;
  }

  void PublishEstop() {
    std_msgs::Bool b;
    b.data = filter_->estop();
    estop_pub_.publish(b);
  }

  void OnTimer(const ros::TimerEvent&) {
    const double now = ros::Time::now().toSec();
    try {
      filter_->SetTf(
          tf_buffer_.lookupTransform(odom_frame_, base_frame_, ros::Time(0)).header.stamp.toSec());
    } catch (const tf2::TransformException&) {
      // No tf at all: the filter's tf age keeps growing and it stops the robot.
    }
    const nav::Twist2 out = filter_->Update(now, last_s_ > 0.0 ? now - last_s_ : 1.0 / rate_hz_);
    last_s_ = now;
    geometry_msgs::Twist cmd;
    cmd.linear.x = out.vx;
    cmd.linear.y = out.vy;
    cmd.angular.z = out.wz;
    cmd_pub_.publish(cmd);
    const std::string state = nav::ToString(filter_->state());
    if (state != last_state_) {
      if (last_state_ != "" || state != "no_command") ROS_INFO("explore_safety: %s", state.c_str());
      std_msgs::String s;
      s.data = state;
      state_pub_.publish(s);
      last_state_ = state;
    }
  }

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  sim::RobotModel robot_;
  nav::SafetyOptions options_;
  std::optional<nav::SafetyFilter> filter_;
  std::optional<Pose2> laser_in_base_;
  double rate_hz_ = 20.0, last_s_ = 0.0;
  std::string odom_frame_ = "odom", base_frame_ = "base_link", last_state_;
  ros::Publisher cmd_pub_, state_pub_, estop_pub_;
  ros::Subscriber cmd_sub_, scan_sub_, odom_sub_, estop_sub_;
  ros::ServiceServer clear_srv_;
  ros::Timer timer_;
};

}  // namespace
}  // namespace explore

int main(int argc, char** argv) {
  ros::init(argc, argv, "explore_safety");
  try {
    explore::SafetyNode node;
    ros::spin();
  } catch (const std::exception& e) {
    std::cerr << "explore_safety: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
