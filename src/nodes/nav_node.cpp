// explore_nav: the ROS bridge of the navigation core (src/nav): costmap from /map and /scan,
// A* global plans, TEB local control, behind the standard move_base action.
#include <actionlib/server/simple_action_server.h>
#include <explore/Bumper.h>
#include <geometry_msgs/Twist.h>
#include <move_base_msgs/MoveBaseAction.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Header.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "explore/nav/navigator.hpp"
#include "explore/nav/twist_history.hpp"
#include "explore/sim/robot_model.hpp"
#include "param_reader.hpp"
#include "ros_conversions.hpp"

namespace explore {
namespace {

using MoveBaseServer = actionlib::SimpleActionServer<move_base_msgs::MoveBaseAction>;

using ros_bridge::ParamReader;
using ros_bridge::PoseOf;
using ros_bridge::QuaternionOf;
using ros_bridge::YawOf;


void ReadCostmapOptions(ParamReader& r, nav::CostmapOptions& o) {
  EXPLORE_READ(r, "costmap/", o, inflation_radius_m);
  EXPLORE_READ(r, "costmap/", o, cost_scaling_factor);
  EXPLORE_READ(r, "costmap/", o, occupied_threshold);
  EXPLORE_READ(r, "costmap/", o, unknown_is_traversable);
  EXPLORE_READ(r, "costmap/", o, unknown_cost);
  EXPLORE_READ(r, "costmap/", o, unknown_padding_m);
}

void ReadAStarOptions(ParamReader& r, nav::AStarOptions& o) {
  EXPLORE_READ(r, "astar/", o, cost_factor);
  EXPLORE_READ(r, "astar/", o, start_escape_radius_m);
  EXPLORE_READ(r, "astar/", o, goal_tolerance_m);
  EXPLORE_READ(r, "astar/", o, goal_clearance_m);
  EXPLORE_READ(r, "astar/", o, goal_clearance_radius_m);
  int max_expansions = static_cast<int>(o.max_expansions);
  r.Read("astar/max_expansions", &max_expansions);
  o.max_expansions = max_expansions;
  EXPLORE_READ(r, "astar/", o, time_budget_s);
}

void ReadTebOptions(ParamReader& r, nav::teb::TebOptions& o) {
  EXPLORE_READ(r, "teb/", o, holonomic);
  EXPLORE_READ(r, "teb/", o, max_vel_x_mps);
  EXPLORE_READ(r, "teb/", o, max_vel_x_backwards_mps);
  EXPLORE_READ(r, "teb/", o, max_vel_y_mps);
  EXPLORE_READ(r, "teb/", o, max_speed_mps);
  EXPLORE_READ(r, "teb/", o, max_vel_theta_radps);
  EXPLORE_READ(r, "teb/", o, acc_lim_x_mps2);
  EXPLORE_READ(r, "teb/", o, acc_lim_y_mps2);
  EXPLORE_READ(r, "teb/", o, acc_lim_theta_radps2);
  EXPLORE_READ(r, "teb/", o, dt_ref_s);
  EXPLORE_READ(r, "teb/", o, dt_hysteresis_s);
  EXPLORE_READ(r, "teb/", o, min_samples);
  EXPLORE_READ(r, "teb/", o, max_samples);
  EXPLORE_READ(r, "teb/", o, horizon_m);
  EXPLORE_READ(r, "teb/", o, progress_window_m);
  EXPLORE_READ(r, "teb/", o, min_obstacle_dist_m);
  EXPLORE_READ(r, "teb/", o, inflation_dist_m);
  EXPLORE_READ(r, "teb/", o, weight_path);
  EXPLORE_READ(r, "teb/", o, weight_obstacle);
  EXPLORE_READ(r, "teb/", o, weight_inflation);
  EXPLORE_READ(r, "teb/", o, weight_velocity);
  EXPLORE_READ(r, "teb/", o, weight_acceleration);
  EXPLORE_READ(r, "teb/", o, weight_time);
  EXPLORE_READ(r, "teb/", o, weight_kinematics_nh);
  EXPLORE_READ(r, "teb/", o, weight_kinematics_forward);
  EXPLORE_READ(r, "teb/", o, penalty_epsilon);
  EXPLORE_READ(r, "teb/", o, max_iterations);
  EXPLORE_READ(r, "teb/", o, time_budget_s);
  EXPLORE_READ(r, "teb/", o, collision_check_poses);
  EXPLORE_READ(r, "teb/", o, control_lookahead_s);
  EXPLORE_READ(r, "teb/", o, xy_goal_tolerance_m);
  EXPLORE_READ(r, "teb/", o, yaw_goal_tolerance_rad);
  EXPLORE_READ(r, "teb/", o, goal_max_speed_mps);
}

nav::NavigatorOptions ReadNavigatorOptions(ParamReader& r, const sim::FootprintOptions& fp) {
  nav::NavigatorOptions o;
  ReadCostmapOptions(r, o.costmap);
  ReadAStarOptions(r, o.astar);
  ReadTebOptions(r, o.teb);
  nav::ApplyFootprint(fp, &o);
  EXPLORE_READ(r, "smoother/", o.smoother, resample_step_m);
  EXPLORE_READ(r, "ompl/", o.ompl, time_budget_s);
  EXPLORE_READ(r, "ompl/", o.ompl, range_m);
  EXPLORE_READ(r, "ompl/", o.ompl, check_resolution_m);
  EXPLORE_READ(r, "ompl/", o.ompl, max_cost);
  EXPLORE_READ(r, "", o, global_planner);
  EXPLORE_READ(r, "", o, replan_period_s);
  EXPLORE_READ(r, "", o, stuck_timeout_s);
  EXPLORE_READ(r, "", o, stuck_min_progress_m);
  EXPLORE_READ(r, "", o, oscillation_timeout_s);
  EXPLORE_READ(r, "", o, oscillation_distance_m);
  EXPLORE_READ(r, "", o, goal_timeout_s);
  EXPLORE_READ(r, "", o, collision_abort_s);
  EXPLORE_READ(r, "", o, escape_speed_mps);
  EXPLORE_READ(r, "", o, bump_backoff_m);
  EXPLORE_READ(r, "", o, abort_on_bumper);
  EXPLORE_READ(r, "", o, use_scan_obstacles);
  EXPLORE_READ(r, "", o, obstacle_range_m);
  EXPLORE_READ(r, "", o, goal_beyond_map_m);
  nav::Validate(o);
  return o;
}

class NavNode {
 public:
  NavNode()
      : pnh_("~"),
        tf_listener_(tf_buffer_),
        server_(nh_, "move_base", false),
        sensor_spinner_(1, &sensor_queue_) {
    const sim::FootprintOptions fp = ros_bridge::ReadRobotModel(nh_).footprint;
    ParamReader r(pnh_);
    navigator_ = std::make_unique<nav::Navigator>(ReadNavigatorOptions(r, fp));
    r.Read("controller_frequency_hz", &controller_hz_);
    r.Read("control_on_scan", &control_on_scan_);
    r.Read("tf_wait_s", &tf_wait_s_);
    r.Read("costmap_publish_period_s", &costmap_period_s_);
    r.Read("frames/map", &map_frame_);
    r.Read("frames/base", &base_frame_);
    r.Read("frames/odom", &odom_frame_);
    r.RequireAllUsed("config/nav.yaml");

    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    global_plan_pub_ = pnh_.advertise<nav_msgs::Path>("global_plan", 1, true);
    local_plan_pub_ = pnh_.advertise<nav_msgs::Path>("local_plan", 1);
    costmap_pub_ = pnh_.advertise<nav_msgs::OccupancyGrid>("costmap", 1, true);
    ack_pub_ = pnh_.advertise<std_msgs::Header>("scan_ack", 10);
    map_sub_ = nh_.subscribe("map", 1, &NavNode::OnMap, this);
    const auto no_delay = ros::TransportHints().tcpNoDelay();
    scan_sub_ = nh_.subscribe("scan", 5, &NavNode::OnScan, this, no_delay);
    // Odometry and bumpers on their own queue and thread: a control cycle that waits for the
    // odometry at its scan's stamp must not wait behind callbacks queued for the same mutex.
    ros::NodeHandle sensor_nh;
    sensor_nh.setCallbackQueue(&sensor_queue_);
    odom_sub_ = sensor_nh.subscribe("odom", 50, &NavNode::OnOdom, this, no_delay);
    bumper_sub_ = sensor_nh.subscribe("bumper", 20, &NavNode::OnBumper, this, no_delay);
    sensor_spinner_.start();
    server_.registerGoalCallback([this] { OnGoal(); });
    server_.registerPreemptCallback([this] { OnPreempt(); });
    server_.start();
    if (!control_on_scan_) {
      timer_ = nh_.createTimer(ros::Duration(1.0 / controller_hz_), [this](const ros::TimerEvent&) {
        std::lock_guard<std::mutex> lock(mutex_);
        ControlCycle(ros::Time());
      });
    }
    ROS_INFO("explore_nav: move_base ready (hull %.2f x %.2f m, %s control)", fp.hull_length_m(),
             fp.hull_width_m(), control_on_scan_ ? "per-scan" : "timer");
  }

 private:
  void OnMap(const nav_msgs::OccupancyGrid::ConstPtr& msg) {
    const grid::GridMap map = ros_bridge::FromOccupancyGrid(*msg);
    std::lock_guard<std::mutex> lock(mutex_);
    navigator_->SetMap(map);
    const ros::Time now = ros::Time::now();
    if ((now - last_costmap_pub_).toSec() >= costmap_period_s_ || now < last_costmap_pub_) {
      PublishCostmap(msg->header.stamp);
      last_costmap_pub_ = now;
    }
  }

  void OnScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    // The laser's pose when the scan was taken, not the latest one the listener has: /tf and
    // /scan arrive on separate connections, and a listener thread that falls behind (a busy
    // machine) would place the scan where the robot was steps ago.
    const ros::Time stamp = msg->header.stamp;
    if (navigator_->options().use_scan_obstacles && navigator_->has_map()) {
      if (const auto laser = PoseAt(msg->header.frame_id, stamp)) {
        navigator_->SetScan(*laser, msg->ranges, msg->angle_min, msg->angle_increment,
                            msg->range_min, msg->range_max);
      }
    }
    if (control_on_scan_) ControlCycle(stamp);
    std_msgs::Header ack;
    ack.stamp = msg->header.stamp;
    ack_pub_.publish(ack);
  }

  void OnOdom(const nav_msgs::Odometry::ConstPtr& msg) {
    {
      std::lock_guard<std::mutex> lock(sensor_mutex_);
      twists_.Add(msg->header.stamp.toSec(),
                  {msg->twist.twist.linear.x, msg->twist.twist.linear.y,
                   msg->twist.twist.angular.z});
    }
    sensor_cv_.notify_all();
  }

  void OnBumper(const explore::Bumper::ConstPtr& msg) {
    {
      std::lock_guard<std::mutex> lock(sensor_mutex_);
      bumped_ = bumped_ || msg->front || msg->rear;
      bumper_stamp_ = msg->header.stamp;
    }
    sensor_cv_.notify_all();
  }

  /// The odometry's body twist at stamp (m/s, rad/s; the newest sample not after it) and
  /// whether the bumpers touched since the last cycle. With stamp zero the latest. In lockstep
  /// it first waits, up to tf_wait_s of wall time, for the odometry and (once any was heard)
  /// the bumpers at stamp: the simulator publishes both with each scan. A sample more than a
  /// second after stamp is from before a clock restart and does not count.
  Twist2 SensorsAt(const ros::Time& stamp, bool* bumped) {
    std::unique_lock<std::mutex> lock(sensor_mutex_);
    if (!stamp.isZero() && control_on_scan_) {
      auto current = [&](double t) { return t >= stamp.toSec() && t < stamp.toSec() + 1.0; };
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::duration<double>(tf_wait_s_);
      const bool arrived = sensor_cv_.wait_until(lock, deadline, [&] {
        const std::optional<double> odom = twists_.newest_stamp_s();
        return !ros::ok() || (odom && current(*odom) &&
                              (bumper_stamp_.isZero() || current(bumper_stamp_.toSec())));
      });
      if (!arrived) {
        ROS_WARN_THROTTLE(5.0, "explore_nav: no odometry or bumpers at %.3f s after %.2f s: "
                          "the latest", stamp.toSec(), tf_wait_s_);
      }
    }
    *bumped = bumped_;
    bumped_ = false;
    return (stamp.isZero() ? twists_.Latest() : twists_.At(stamp.toSec())).value_or(Twist2{});
  }

  void OnGoal() {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto goal = server_.acceptNewGoal();
    Pose2 pose{goal->target_pose.pose.position.x, goal->target_pose.pose.position.y,
               YawOf(goal->target_pose.pose.orientation)};
    if (!goal->target_pose.header.frame_id.empty() &&
        goal->target_pose.header.frame_id != map_frame_) {
      try {
        const auto tf = tf_buffer_.lookupTransform(map_frame_, goal->target_pose.header.frame_id,
                                                   ros::Time(0));
        pose = Compose(PoseOf(tf), pose);
      } catch (const tf2::TransformException& e) {
        navigator_->Cancel();
        Abort(std::string("goal frame: ") + e.what());
        return;
      }
    }
    {
      std::lock_guard<std::mutex> sensors(sensor_mutex_);
      bumped_ = false;
    }
    navigator_->SetGoal(pose, ros::Time::now().toSec());
  }

  void OnPreempt() {
    std::lock_guard<std::mutex> lock(mutex_);
    navigator_->Cancel();
    Stop();
    server_.setPreempted(move_base_msgs::MoveBaseResult(), "preempted");
  }

  void Abort(const std::string& reason) {
    Stop();
    ROS_INFO("explore_nav: goal aborted: %s", reason.c_str());
    server_.setAborted(move_base_msgs::MoveBaseResult(), reason);
  }

  void Stop() { cmd_pub_.publish(geometry_msgs::Twist()); }

  /// Pose of frame in the map frame and in *at the time it holds for: with stamp zero the
  /// latest; otherwise the frame in the odometry frame at stamp under the latest map -> odom
  /// correction (how a robot places a scan: its odometry then, its localisation now; nothing
  /// waits for the SLAM's answer to this very scan). In lockstep it waits up to tf_wait_s of
  /// wall time for the odometry at stamp (sim time stands still meanwhile); otherwise, or after
  /// that, it takes the latest (a robot whose odometry stalled must not stall the node).
  /// nullopt when there is none.
  std::optional<Pose2> PoseAt(const std::string& frame, const ros::Time& stamp,
                              ros::Time* at = nullptr) {
    try {
      if (!stamp.isZero()) {
        const double wait_s = control_on_scan_ ? tf_wait_s_ : 0.0;
        const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(wait_s);
        for (;;) {
          if (tf_buffer_.canTransform(map_frame_, ros::Time(0), frame, stamp, odom_frame_)) {
            if (at != nullptr) *at = stamp;
            return PoseOf(tf_buffer_.lookupTransform(map_frame_, ros::Time(0), frame, stamp,
                                                     odom_frame_));
          }
          if (ros::WallTime::now() >= deadline || !ros::ok()) break;
          ros::WallDuration(0.0005).sleep();
        }
        if (wait_s > 0.0) {
          ROS_WARN_THROTTLE(5.0, "explore_nav: no %s -> %s at %.3f s after %.2f s: the latest",
                            odom_frame_.c_str(), frame.c_str(), stamp.toSec(), wait_s);
        }
      }
      const geometry_msgs::TransformStamped tf =
          tf_buffer_.lookupTransform(map_frame_, frame, ros::Time(0));
      if (at != nullptr) *at = tf.header.stamp;
      return PoseOf(tf);
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "explore_nav: no pose %s -> %s: %s", map_frame_.c_str(),
                        frame.c_str(), e.what());
      return std::nullopt;
    }
  }

  /// One control cycle: with stamp zero (the timer) on the latest pose and odometry, as on a
  /// robot; in lockstep on the pose and odometry at the scan's stamp, which is then also the
  /// cycle's time. There /scan, /odom, /tf and /clock arrive on separate connections, and
  /// whichever lags would otherwise feed the controller a state some scans old (it drove
  /// the parity episode 6-26% farther than the in-process backend, which steps them together).
  void ControlCycle(const ros::Time& stamp) {
    if (!server_.isActive() || !navigator_->active()) return;
    const ros::Time now = stamp.isZero() ? ros::Time::now() : stamp;
    if (!navigator_->has_map()) {
      ROS_WARN_THROTTLE(5.0, "explore_nav: waiting for /map");
      return;
    }
    ros::Time pose_stamp;
    const std::optional<Pose2> robot = PoseAt(base_frame_, stamp, &pose_stamp);
    if (!robot) {
      Stop();
      return;
    }
    bool bumped = false;
    const Twist2 velocity = SensorsAt(stamp, &bumped);
    const nav::CycleResult r = navigator_->Cycle(now.toSec(), *robot, velocity, bumped);
    if (r.replanned) PublishPath(global_plan_pub_, navigator_->global_path(), now);
    switch (r.state) {
      case nav::GoalState::kIdle:
        return;
      case nav::GoalState::kSucceeded:
        Stop();
        server_.setSucceeded(move_base_msgs::MoveBaseResult(), r.message);
        return;
      case nav::GoalState::kAborted:
        Abort(r.message);
        return;
      case nav::GoalState::kActive:
        break;
    }
    move_base_msgs::MoveBaseFeedback feedback;
    feedback.base_position.header.stamp = pose_stamp;  // the time the pose holds for
    feedback.base_position.header.frame_id = map_frame_;
    feedback.base_position.pose.position.x = robot->x;
    feedback.base_position.pose.position.y = robot->y;
    feedback.base_position.pose.orientation = QuaternionOf(robot->yaw);
    server_.publishFeedback(feedback);
    geometry_msgs::Twist cmd;
    cmd.linear.x = r.cmd.vx;
    cmd.linear.y = r.cmd.vy;
    cmd.angular.z = r.cmd.wz;
    cmd_pub_.publish(cmd);
    std::vector<Eigen::Vector2d> band;
    for (const Pose2& p : navigator_->band().poses) band.emplace_back(p.x, p.y);
    PublishPath(local_plan_pub_, band, now);
  }

  void PublishPath(const ros::Publisher& pub, const std::vector<Eigen::Vector2d>& points,
                   const ros::Time& stamp) {
    nav_msgs::Path path;
    path.header.stamp = stamp;
    path.header.frame_id = map_frame_;
    for (const auto& p : points) {
      geometry_msgs::PoseStamped ps;
      ps.header = path.header;
      ps.pose.position.x = p.x();
      ps.pose.position.y = p.y();
      ps.pose.orientation.w = 1.0;
      path.poses.push_back(ps);
    }
    pub.publish(path);
  }

  void PublishCostmap(const ros::Time& stamp) {
    const nav::Costmap& costmap = navigator_->costmap();
    grid::GridMap costs;
    costs.width = costmap.width();
    costs.height = costmap.height();
    costs.resolution_m = costmap.resolution_m();
    costs.origin_x_m = costmap.origin_x_m();
    costs.origin_y_m = costmap.origin_y_m();
    costs.cells = costmap.ToOccupancy();
    costmap_pub_.publish(ros_bridge::ToOccupancyGrid(costs, map_frame_, stamp));
  }

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  MoveBaseServer server_;
  std::mutex mutex_;
  std::unique_ptr<nav::Navigator> navigator_;
  ros::Publisher cmd_pub_, global_plan_pub_, local_plan_pub_, costmap_pub_, ack_pub_;
  ros::CallbackQueue sensor_queue_;  // before the subscribers that use it
  ros::Subscriber map_sub_, scan_sub_, odom_sub_, bumper_sub_;
  ros::Timer timer_;
  std::mutex sensor_mutex_;  // odometry and bumpers; taken after mutex_, never before
  std::condition_variable sensor_cv_;
  nav::TwistHistory twists_{64};  // 1.6 s at the simulator's 40 Hz
  bool bumped_ = false;     // contact since the last control cycle
  ros::Time bumper_stamp_;  // of the latest /bumper message; zero before any
  ros::Time last_costmap_pub_;
  double controller_hz_ = 10.0, costmap_period_s_ = 1.0, tf_wait_s_ = 0.5;
  bool control_on_scan_ = false;
  std::string map_frame_ = "map", base_frame_ = "base_link", odom_frame_ = "odom";
  ros::AsyncSpinner sensor_spinner_;  // last: it stops before what its callbacks use goes
};

}  // namespace
}  // namespace explore

int main(int argc, char** argv) {
  ros::init(argc, argv, "explore_nav");
  try {
    explore::NavNode node;
    ros::AsyncSpinner spinner(2);
    spinner.start();
    ros::waitForShutdown();
  } catch (const std::exception& e) {
    // stderr directly: the node exits before rosconsole would flush.
    std::cerr << "explore_nav: " << e.what() << std::endl;
    ROS_FATAL("explore_nav: %s", e.what());
    return 1;
  }
  return 0;
}
