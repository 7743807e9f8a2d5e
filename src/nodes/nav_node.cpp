// explore_nav: the ROS bridge of the navigation core (src/nav): costmap from /map and /scan,
// A* global plans, TEB local control, behind the standard move_base action.
#include <actionlib/server/simple_action_server.h>
#include <explore/Bumper.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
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
#include <deque>
#include <iostream>
#include <iterator>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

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
  EXPLORE_READ(r, "", o, detour_factor);
  EXPLORE_READ(r, "", o, detour_slack_m);
  EXPLORE_READ(r, "", o, oscillation_distance_m);
  EXPLORE_READ(r, "", o, goal_timeout_s);
  EXPLORE_READ(r, "", o, collision_abort_s);
  EXPLORE_READ(r, "", o, escape_speed_mps);
  EXPLORE_READ(r, "", o, bump_backoff_m);
  EXPLORE_READ(r, "", o, abort_on_bumper);
  EXPLORE_READ(r, "", o, use_scan_obstacles);
  EXPLORE_READ(r, "", o, obstacle_range_m);
  EXPLORE_READ(r, "", o, goal_beyond_map_m);
  EXPLORE_READ(r, "", o, explored_goal_radius_m);
  EXPLORE_READ(r, "", o, contact_memory_s);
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
    nav::NavigatorOptions options = ReadNavigatorOptions(r, fp);
    r.Read("controller_frequency_hz", &controller_hz_);
    r.Read("control_on_scan", &control_on_scan_);
    // In lockstep sim time waits for the controller, as in the in-process backend, and the
    // same episode should come out whatever the machine's load.
    if (control_on_scan_) nav::WithoutWallClockBudgets(&options);
    navigator_ = std::make_unique<nav::Navigator>(options);
    r.Read("tf_wait_s", &tf_wait_s_);
    r.Read("hold_between_goals", &hold_between_goals_);
    r.Read("hold_after_result_s", &hold_after_result_s_);
    r.Read("map_latency_s", &map_latency_s_);
    r.Read("costmap_publish_period_s", &costmap_period_s_);
    r.Read("frames/map", &map_frame_);
    r.Read("frames/base", &base_frame_);
    r.Read("frames/odom", &odom_frame_);
    r.RequireAllUsed("config/nav.yaml");

    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    global_plan_pub_ = pnh_.advertise<nav_msgs::Path>("global_plan", 1, true);
    local_plan_pub_ = pnh_.advertise<nav_msgs::Path>("local_plan", 1);
    costmap_pub_ = pnh_.advertise<nav_msgs::OccupancyGrid>("costmap", 1, true);
    ack_pub_ = pnh_.advertise<geometry_msgs::TwistStamped>("command_ack", 10);
    holding_pub_ = pnh_.advertise<std_msgs::Header>("holding", 10);
    // Not 1: in lockstep a map that a newer one replaced in the queue before it was read would
    // never reach the costmap at its own time (map_latency_s after its stamp).
    map_sub_ = nh_.subscribe("map", 4, &NavNode::OnMap, this);
    const auto no_delay = ros::TransportHints().tcpNoDelay();
    scan_sub_ = nh_.subscribe("scan", 5, &NavNode::OnScan, this, no_delay);
    // Odometry and bumpers on their own queue and thread: a control cycle that waits for the
    // odometry at its scan's stamp must not wait behind callbacks queued for the same mutex.
    ros::NodeHandle sensor_nh;
    sensor_nh.setCallbackQueue(&sensor_queue_);
    odom_sub_ = sensor_nh.subscribe("odom", 50, &NavNode::OnOdom, this, no_delay);
    bumper_sub_ = sensor_nh.subscribe("bumper", 20, &NavNode::OnBumper, this, no_delay);
    if (hold_between_goals_) {
      sim_reset_sub_ = nh_.subscribe("sim_reset", 10, &NavNode::OnSimReset, this);
    }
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
    grid::GridMap map = ros_bridge::FromOccupancyGrid(*msg);
    std::lock_guard<std::mutex> lock(mutex_);
    // explore_slam stamps map_load_time with its session's first scan.
    latest_session_s_ = std::max(latest_session_s_, msg->info.map_load_time.toSec());
    if (result_s_ && latest_session_s_ > *result_s_) session_map_pending_ = false;
    if (control_on_scan_ && map_latency_s_ > 0.0) {
      pending_maps_.emplace_back(msg->header.stamp, std::move(map));  // for OnScan
      return;
    }
    ApplyMap(map, msg->header.stamp);
  }

  void ApplyMap(const grid::GridMap& map, const ros::Time& stamp) {
    navigator_->SetMap(map);
    const ros::Time now = ros::Time::now();
    if ((now - last_costmap_pub_).toSec() >= costmap_period_s_ || now < last_costmap_pub_) {
      PublishCostmap(stamp);
      last_costmap_pub_ = now;
    }
  }

  /// Lockstep: the newest map stamped map_latency_s or more before the scan at stamp goes to
  /// the costmap, as in the in-process backend, whenever it arrived (it comes on its own
  /// connection, a cycle sooner or later with the machine's load). A map stamped after the
  /// scan by more than a second is from before a clock restart and goes at once.
  void ApplyDueMaps(const ros::Time& stamp) {
    auto due = pending_maps_.end();
    for (auto it = pending_maps_.begin(); it != pending_maps_.end(); ++it) {
      const double t = it->first.toSec();
      if (t <= stamp.toSec() - map_latency_s_ + 1e-9 || t > stamp.toSec() + 1.0) due = it;
    }
    if (due == pending_maps_.end()) return;
    ApplyMap(due->second, due->first);
    pending_maps_.erase(pending_maps_.begin(), std::next(due));
  }

  void OnScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    // The laser's pose when the scan was taken, not the latest one the listener has: /tf and
    // /scan arrive on separate connections, and a listener thread that falls behind (a busy
    // machine) would place the scan where the robot was steps ago.
    const ros::Time stamp = msg->header.stamp;
    ApplyDueMaps(stamp);
    if (navigator_->options().use_scan_obstacles && navigator_->has_map()) {
      if (const auto laser = PoseAt(msg->header.frame_id, stamp)) {
        navigator_->SetScan(*laser, msg->ranges, msg->angle_min, msg->angle_increment,
                            msg->range_min, msg->range_max);
      }
    }
    if (control_on_scan_) ControlCycle(stamp);
    last_scan_s_ = stamp.toSec();
    if (result_s_ && stamp.toSec() < *result_s_) result_s_.reset();  // the clock went back
    if (pending_goal_ && (!result_s_ || stamp.toSec() > *result_s_ + hold_after_result_s_)) {
      StartGoal(*pending_goal_, stamp);
    }
    // Holding sim time between goals: this scan's ack waits for the next goal (or a reset).
    if (hold_between_goals_ && control_on_scan_ && result_s_ && !server_.isActive() &&
        !session_map_pending_ && stamp.toSec() > *result_s_ + hold_after_result_s_) {
      held_ack_ = stamp;
      // The decision node reads the robot's pose at this stamp: where the held graph stands,
      // as the in-process backend's pose after it stood, whenever that node looks.
      std_msgs::Header holding;
      holding.stamp = stamp;
      holding_pub_.publish(holding);
      return;
    }
    Ack(stamp);
  }

  /// Lockstep: done with the scan at stamp, and the command in force after it. The simulator
  /// takes its command from this message, not from /cmd_vel: on its own connection a command
  /// can reach it after it has stepped on.
  void Ack(const ros::Time& stamp) {
    geometry_msgs::TwistStamped ack;
    ack.header.stamp = stamp;
    ack.twist = last_cmd_;
    ack_pub_.publish(ack);
  }

  /// Ends a hold between goals: the held scan is acked and sim time runs on.
  void Release() {
    result_s_.reset();
    session_map_pending_ = false;
    if (!held_ack_.isZero()) Ack(held_ack_);
    held_ack_ = ros::Time();
  }

  /// A simulator reset starts an episode: sim time runs on until hold_after_result_s after it
  /// (the decision node waits for the SLAM's first map of the episode), or until that map has
  /// come if it is later, and then stands until the first goal.
  void OnSimReset(const std_msgs::Header::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    Release();
    navigator_->ForgetContacts();  // marks of the last episode, in the last SLAM session's frame
    result_s_ = msg->stamp.toSec();
    // The new session's first map can come before this message (another connection).
    session_map_pending_ = latest_session_s_ <= *result_s_;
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
    // Holding between goals, a goal that comes before the hold begins (the decision node is
    // quicker than hold_after_result_s at an episode's start) waits for that scan, as the
    // in-process backend stands that long whenever the decision comes.
    if (hold_between_goals_ && control_on_scan_ && result_s_ &&
        last_scan_s_ <= *result_s_ + hold_after_result_s_) {
      pending_goal_ = pose;
      return;
    }
    StartGoal(pose, ros::Time::now());
  }

  void StartGoal(const Pose2& pose, const ros::Time& now) {
    {
      std::lock_guard<std::mutex> sensors(sensor_mutex_);
      bumped_ = false;
    }
    navigator_->SetGoal(pose, now.toSec());
    pending_goal_.reset();
    Release();
  }

  void OnPreempt() {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_goal_.reset();
    navigator_->Cancel();
    Stop();
    server_.setPreempted(move_base_msgs::MoveBaseResult(), "preempted");
    // A cancel ends the goal; a new goal that preempts it starts at once (OnGoal follows).
    if (!server_.isNewGoalAvailable()) result_s_ = ros::Time::now().toSec();
  }

  void Abort(const std::string& reason) {
    Stop();
    ROS_INFO("explore_nav: goal aborted: %s", reason.c_str());
    server_.setAborted(move_base_msgs::MoveBaseResult(), reason);
    result_s_ = ros::Time::now().toSec();
  }

  void Stop() { PublishCommand(geometry_msgs::Twist()); }

  void PublishCommand(const geometry_msgs::Twist& cmd) {
    last_cmd_ = cmd;
    cmd_pub_.publish(cmd);
  }

  /// Pose of frame in the map frame and in *at the time it holds for: with stamp zero the
  /// latest; otherwise, with the timer, the frame in the odometry frame at stamp under the
  /// latest map -> odom correction (how a robot places a scan: its odometry then, its
  /// localisation now; nothing waits for the SLAM's answer to this very scan). In lockstep it
  /// waits up to tf_wait_s of wall time (sim time stands still meanwhile) for the map -> odom
  /// of stamp itself, the
  /// SLAM's answer to this scan, as the in-process backend uses it (a SLAM that misses three
  /// scans in a row is not waited for again); without it, for the odometry at stamp under the
  /// latest correction; otherwise, or after that, it takes the latest (a robot whose odometry
  /// stalled must not stall the node). nullopt when there is none.
  std::optional<Pose2> PoseAt(const std::string& frame, const ros::Time& stamp,
                              ros::Time* at = nullptr) {
    try {
      if (!stamp.isZero()) {
        const double wait_s = control_on_scan_ ? tf_wait_s_ : 0.0;
        const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(wait_s);
        // Polls ready() until the deadline (sim time stands still meanwhile).
        auto arrives = [&](auto ready) {
          for (;;) {
            if (ready()) return true;
            if (ros::WallTime::now() >= deadline || !ros::ok()) return false;
            ros::WallDuration(0.0005).sleep();
          }
        };
        // Once a correction exists at all: before the SLAM's first scan there is nothing to
        // wait for.
        if (control_on_scan_ && exact_misses_ < kMaxExactMisses &&
            tf_buffer_.canTransform(map_frame_, odom_frame_, ros::Time(0))) {
          if (arrives([&] { return tf_buffer_.canTransform(map_frame_, frame, stamp); })) {
            exact_misses_ = 0;
            if (at != nullptr) *at = stamp;
            return PoseOf(tf_buffer_.lookupTransform(map_frame_, frame, stamp));
          }
          if (++exact_misses_ == kMaxExactMisses) {
            ROS_WARN("explore_nav: no %s -> %s at the scans' stamps %d times running: the "
                     "SLAM does not answer every scan; from now on the latest correction",
                     map_frame_.c_str(), odom_frame_.c_str(), kMaxExactMisses);
          }
        }
        if (arrives([&] {
              return tf_buffer_.canTransform(map_frame_, ros::Time(0), frame, stamp, odom_frame_);
            })) {
          if (at != nullptr) *at = stamp;
          return PoseOf(tf_buffer_.lookupTransform(map_frame_, ros::Time(0), frame, stamp,
                                                   odom_frame_));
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
        result_s_ = now.toSec();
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
    PublishCommand(cmd);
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
  ros::Publisher holding_pub_;
  ros::CallbackQueue sensor_queue_;  // before the subscribers that use it
  ros::Subscriber sim_reset_sub_, map_sub_, scan_sub_, odom_sub_, bumper_sub_;
  ros::Timer timer_;
  std::mutex sensor_mutex_;  // odometry and bumpers; taken after mutex_, never before
  std::condition_variable sensor_cv_;
  nav::TwistHistory twists_{64};  // 1.6 s at the simulator's 40 Hz
  bool bumped_ = false;     // contact since the last control cycle
  ros::Time bumper_stamp_;  // of the latest /bumper message; zero before any
  ros::Time last_costmap_pub_;
  double controller_hz_ = 10.0, costmap_period_s_ = 1.0, tf_wait_s_ = 0.5;
  // Lockstep waits for the SLAM's map -> odom of each scan until it misses this often in a row.
  static constexpr int kMaxExactMisses = 3;
  int exact_misses_ = 0;
  // Holding sim time between goals (lockstep, goals from a program): a goal's end, sim s, and
  // the scan whose ack waits for the next goal.
  bool hold_between_goals_ = false;
  double hold_after_result_s_ = 1.5;
  std::optional<double> result_s_;
  bool session_map_pending_ = false;  // after a reset, until the new SLAM session's first map
  geometry_msgs::Twist last_cmd_;  // the latest on /cmd_vel
  double latest_session_s_ = -1.0;  // newest map_load_time of a /map received, sim s
  std::optional<Pose2> pending_goal_;  // accepted, started at the scan the hold would begin
  double last_scan_s_ = 0.0;
  ros::Time held_ack_;
  // Lockstep: maps received and not yet due (see ApplyDueMaps), oldest first.
  double map_latency_s_ = 0.25;
  std::deque<std::pair<ros::Time, grid::GridMap>> pending_maps_;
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
