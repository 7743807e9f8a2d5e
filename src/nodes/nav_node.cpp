// explore_nav: the ROS bridge of the navigation core (src/nav): costmap from /map and /scan,
// A* global plans, TEB local control, behind the standard move_base action.
#include <actionlib/server/simple_action_server.h>
#include <explore/Bumper.h>
#include <geometry_msgs/Twist.h>
#include <move_base_msgs/MoveBaseAction.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Header.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "explore/nav/astar_planner.hpp"
#include "explore/nav/costmap.hpp"
#include "explore/nav/ompl_planner.hpp"
#include "explore/nav/path_smoother.hpp"
#include "explore/nav/teb/teb_planner.hpp"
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


nav::CostmapOptions ReadCostmapOptions(ParamReader& r, const sim::FootprintOptions& fp) {
  nav::CostmapOptions o;
  o.inscribed_radius_m = 0.5 * fp.hull_width_m();
  EXPLORE_READ(r, "costmap/", o, inflation_radius_m);
  EXPLORE_READ(r, "costmap/", o, cost_scaling_factor);
  EXPLORE_READ(r, "costmap/", o, occupied_threshold);
  EXPLORE_READ(r, "costmap/", o, unknown_is_traversable);
  EXPLORE_READ(r, "costmap/", o, unknown_cost);
  EXPLORE_READ(r, "costmap/", o, unknown_padding_m);
  return o;
}

nav::AStarOptions ReadAStarOptions(ParamReader& r) {
  nav::AStarOptions o;
  EXPLORE_READ(r, "astar/", o, cost_factor);
  EXPLORE_READ(r, "astar/", o, start_escape_radius_m);
  EXPLORE_READ(r, "astar/", o, goal_tolerance_m);
  int max_expansions = static_cast<int>(o.max_expansions);
  r.Read("astar/max_expansions", &max_expansions);
  o.max_expansions = max_expansions;
  EXPLORE_READ(r, "astar/", o, time_budget_s);
  return o;
}

nav::teb::TebOptions ReadTebOptions(ParamReader& r, const sim::FootprintOptions& fp) {
  nav::teb::TebOptions o;
  // The hull (body and bumpers) as two circles of half its width along its length.
  o.footprint_circle_radius_m = 0.5 * fp.hull_width_m();
  o.footprint_circle_offset_m = std::max(0.0, 0.5 * (fp.hull_length_m() - fp.hull_width_m()));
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
  return o;
}

class NavNode {
 public:
  NavNode()
      : pnh_("~"),
        tf_listener_(tf_buffer_),
        server_(nh_, "move_base", false) {
    const sim::FootprintOptions fp = ros_bridge::ReadRobotModel(nh_).footprint;
    ParamReader r(pnh_);
    costmap_ = std::make_unique<nav::Costmap>(ReadCostmapOptions(r, fp));
    astar_ = std::make_unique<nav::AStarPlanner>(ReadAStarOptions(r));
    teb_ = std::make_unique<nav::teb::TebPlanner>(ReadTebOptions(r, fp));
    EXPLORE_READ(r, "smoother/", smoother_, resample_step_m);
    r.Read("global_planner", &global_planner_);
    if (global_planner_ != "astar" && global_planner_ != "ompl") {
      throw std::runtime_error("~global_planner must be astar or ompl, not " + global_planner_);
    }
    EXPLORE_READ(r, "ompl/", ompl_, time_budget_s);
    EXPLORE_READ(r, "ompl/", ompl_, range_m);
    EXPLORE_READ(r, "ompl/", ompl_, check_resolution_m);
    EXPLORE_READ(r, "ompl/", ompl_, max_cost);
    r.Read("controller_frequency_hz", &controller_hz_);
    r.Read("control_on_scan", &control_on_scan_);
    r.Read("replan_period_s", &replan_period_s_);
    r.Read("stuck_timeout_s", &stuck_timeout_s_);
    r.Read("stuck_min_progress_m", &stuck_min_progress_m_);
    r.Read("goal_timeout_s", &goal_timeout_s_);
    r.Read("collision_abort_s", &collision_abort_s_);
    r.Read("abort_on_bumper", &abort_on_bumper_);
    r.Read("costmap_publish_period_s", &costmap_period_s_);
    r.Read("use_scan_obstacles", &use_scan_obstacles_);
    r.Read("frames/map", &map_frame_);
    r.Read("frames/base", &base_frame_);
    r.RequireAllUsed("config/nav.yaml");

    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    global_plan_pub_ = pnh_.advertise<nav_msgs::Path>("global_plan", 1, true);
    local_plan_pub_ = pnh_.advertise<nav_msgs::Path>("local_plan", 1);
    costmap_pub_ = pnh_.advertise<nav_msgs::OccupancyGrid>("costmap", 1, true);
    ack_pub_ = pnh_.advertise<std_msgs::Header>("scan_ack", 10);
    map_sub_ = nh_.subscribe("map", 1, &NavNode::OnMap, this);
    scan_sub_ = nh_.subscribe("scan", 5, &NavNode::OnScan, this);
    odom_sub_ = nh_.subscribe("odom", 5, &NavNode::OnOdom, this);
    bumper_sub_ = nh_.subscribe("bumper", 5, &NavNode::OnBumper, this);
    server_.registerGoalCallback([this] { OnGoal(); });
    server_.registerPreemptCallback([this] { OnPreempt(); });
    server_.start();
    if (!control_on_scan_) {
      timer_ = nh_.createTimer(ros::Duration(1.0 / controller_hz_), [this](const ros::TimerEvent&) {
        std::lock_guard<std::mutex> lock(mutex_);
        ControlCycle();
      });
    }
    ROS_INFO("explore_nav: move_base ready (hull %.2f x %.2f m, %s control)", fp.hull_length_m(),
             fp.hull_width_m(), control_on_scan_ ? "per-scan" : "timer");
  }

 private:
  struct ActiveGoal {
    Pose2 pose;
    ros::Time start;
    ros::Time last_plan;
    ros::Time progress_time;
    double best_distance = 1e18;  // least remaining path length so far, metres
    bool band_reset = false;      // recovery already tried since the last progress
    std::optional<ros::Time> blocked_since;
    std::vector<Eigen::Vector2d> path;
  };

  void OnMap(const nav_msgs::OccupancyGrid::ConstPtr& msg) {
    const grid::GridMap map = ros_bridge::FromOccupancyGrid(*msg);
    std::lock_guard<std::mutex> lock(mutex_);
    costmap_->SetMap(map);
    have_map_ = true;
    const ros::Time now = ros::Time::now();
    if ((now - last_costmap_pub_).toSec() >= costmap_period_s_ || now < last_costmap_pub_) {
      PublishCostmap(msg->header.stamp);
      last_costmap_pub_ = now;
    }
  }

  void OnScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (use_scan_obstacles_ && have_map_) {
      geometry_msgs::TransformStamped tf;
      try {
        tf = tf_buffer_.lookupTransform(map_frame_, msg->header.frame_id, ros::Time(0));
        const double yaw = YawOf(tf.transform.rotation);
        const double c = std::cos(yaw), s = std::sin(yaw);
        std::vector<Eigen::Vector2d> points;
        points.reserve(msg->ranges.size());
        for (size_t i = 0; i < msg->ranges.size(); ++i) {
          const float r = msg->ranges[i];
          if (!std::isfinite(r) || r < msg->range_min || r > msg->range_max) continue;
          const double a = msg->angle_min + i * msg->angle_increment;
          const double lx = r * std::cos(a), ly = r * std::sin(a);
          points.emplace_back(tf.transform.translation.x + c * lx - s * ly,
                              tf.transform.translation.y + s * lx + c * ly);
        }
        costmap_->SetScanObstacles(points);
      } catch (const tf2::TransformException& e) {
        ROS_WARN_THROTTLE(5.0, "explore_nav: no transform %s -> %s: %s", map_frame_.c_str(),
                          msg->header.frame_id.c_str(), e.what());
      }
    }
    if (control_on_scan_) ControlCycle();
    std_msgs::Header ack;
    ack.stamp = msg->header.stamp;
    ack_pub_.publish(ack);
  }

  void OnOdom(const nav_msgs::Odometry::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    velocity_ = {msg->twist.twist.linear.x, msg->twist.twist.linear.y, msg->twist.twist.angular.z};
  }

  void OnBumper(const explore::Bumper::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    bumped_ = bumped_ || msg->front || msg->rear;
  }

  void OnGoal() {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto goal = server_.acceptNewGoal();
    ActiveGoal g;
    g.pose = {goal->target_pose.pose.position.x, goal->target_pose.pose.position.y,
              YawOf(goal->target_pose.pose.orientation)};
    if (!goal->target_pose.header.frame_id.empty() &&
        goal->target_pose.header.frame_id != map_frame_) {
      try {
        const auto tf = tf_buffer_.lookupTransform(map_frame_, goal->target_pose.header.frame_id,
                                                   ros::Time(0));
        g.pose = Compose(PoseOf(tf), g.pose);
      } catch (const tf2::TransformException& e) {
        Abort(std::string("goal frame: ") + e.what());
        return;
      }
    }
    g.start = g.progress_time = ros::Time::now();
    g.last_plan = ros::Time(0);
    goal_ = g;
    bumped_ = false;
    teb_->Reset();
  }

  void OnPreempt() {
    std::lock_guard<std::mutex> lock(mutex_);
    goal_.reset();
    Stop();
    server_.setPreempted(move_base_msgs::MoveBaseResult(), "preempted");
  }

  void Abort(const std::string& reason) {
    goal_.reset();
    Stop();
    ROS_INFO("explore_nav: goal aborted: %s", reason.c_str());
    server_.setAborted(move_base_msgs::MoveBaseResult(), reason);
  }

  void Stop() { cmd_pub_.publish(geometry_msgs::Twist()); }

  std::optional<Pose2> RobotPose() {
    try {
      return PoseOf(tf_buffer_.lookupTransform(map_frame_, base_frame_, ros::Time(0)));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "explore_nav: no robot pose %s -> %s: %s", map_frame_.c_str(),
                        base_frame_.c_str(), e.what());
      return std::nullopt;
    }
  }

  /// Length in metres of the current global path from the point nearest to the robot.
  double RemainingPathLength(const Pose2& robot) const {
    const auto& path = goal_->path;
    if (path.size() < 2) return std::hypot(goal_->pose.x - robot.x, goal_->pose.y - robot.y);
    const Eigen::Vector2d r(robot.x, robot.y);
    size_t nearest = 0;
    double best = 1e18;
    for (size_t i = 0; i < path.size(); ++i) {
      const double d = (path[i] - r).squaredNorm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    double length = std::sqrt(best);
    for (size_t i = nearest + 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
    return length;
  }

  bool Replan(const Pose2& robot, const ros::Time& now) {
    const Eigen::Vector2d start(robot.x, robot.y), goal(goal_->pose.x, goal_->pose.y);
    const nav::PlanResult plan = global_planner_ == "ompl"
                                     ? nav::PlanWithOmpl(*costmap_, start, goal, ompl_)
                                     : astar_->Plan(*costmap_, start, goal);
    goal_->last_plan = now;
    if (!plan.ok()) {
      Abort(nav::ToString(plan.status));
      return false;
    }
    goal_->path = global_planner_ == "ompl"
                      ? nav::ResamplePolyline(plan.path_m, smoother_.resample_step_m)
                      : nav::SmoothPath(*costmap_, plan.cells, smoother_);
    if (plan.goal_moved && !goal_->path.empty()) {
      // The goal cell was blocked: aim for the reachable cell the planner chose instead.
      goal_->pose.x = goal_->path.back().x();
      goal_->pose.y = goal_->path.back().y();
    }
    PublishPath(global_plan_pub_, goal_->path, now);
    return true;
  }

  void ControlCycle() {
    if (!server_.isActive() || !goal_) return;
    const ros::Time now = ros::Time::now();
    if (!have_map_) {
      ROS_WARN_THROTTLE(5.0, "explore_nav: waiting for /map");
      return;
    }
    const std::optional<Pose2> robot = RobotPose();
    if (!robot) {
      Stop();
      return;
    }
    if (abort_on_bumper_ && bumped_) {
      Abort("collision");
      return;
    }
    if (goal_timeout_s_ > 0.0 && (now - goal_->start).toSec() > goal_timeout_s_) {
      Abort("timed_out");
      return;
    }
    const bool replan_due = goal_->path.empty() || now < goal_->last_plan ||
                            (now - goal_->last_plan).toSec() >= replan_period_s_;
    if (replan_due && !Replan(*robot, now)) return;

    const nav::teb::DistanceField field(costmap_->distance_field().data(), costmap_->width(),
                                        costmap_->height(), costmap_->resolution_m(),
                                        costmap_->origin_x_m(), costmap_->origin_y_m());
    const nav::teb::TebResult r = teb_->Plan(*robot, velocity_, goal_->path, goal_->pose, field);
    move_base_msgs::MoveBaseFeedback feedback;
    feedback.base_position.header.stamp = now;
    feedback.base_position.header.frame_id = map_frame_;
    feedback.base_position.pose.position.x = robot->x;
    feedback.base_position.pose.position.y = robot->y;
    feedback.base_position.pose.orientation = QuaternionOf(robot->yaw);
    server_.publishFeedback(feedback);

    if (r.status == nav::teb::TebStatus::kGoalReached) {
      char text[160];
      std::snprintf(text, sizeof(text), "goal reached at (%.3f, %.3f), %.3f m off, %.2f m/s",
                    robot->x, robot->y,
                    std::hypot(goal_->pose.x - robot->x, goal_->pose.y - robot->y),
                    std::hypot(velocity_.vx, velocity_.vy));
      goal_.reset();
      Stop();
      server_.setSucceeded(move_base_msgs::MoveBaseResult(), text);
      return;
    }
    if (r.status != nav::teb::TebStatus::kOk) {
      Stop();
      if (!goal_->blocked_since) goal_->blocked_since = now;
      if ((now - *goal_->blocked_since).toSec() > collision_abort_s_) {
        Abort(r.status == nav::teb::TebStatus::kNoPath ? "no_path" : "collision");
        return;
      }
      teb_->Reset();
      goal_->last_plan = ros::Time(0);  // replan next cycle
      return;
    }
    goal_->blocked_since.reset();
    // Progress is the path length still to go: in a maze the straight-line distance to the
    // goal can grow for a long time on the right way there.
    const double remaining = RemainingPathLength(*robot);
    const double no_progress_s = (now - goal_->progress_time).toSec();
    if (remaining < goal_->best_distance - stuck_min_progress_m_) {
      goal_->best_distance = remaining;
      goal_->progress_time = now;
      goal_->band_reset = false;
    } else if (no_progress_s > stuck_timeout_s_) {
      Abort("stuck");
      return;
    } else if (no_progress_s > stuck_timeout_s_ / 3 && !goal_->band_reset) {
      // Recovery before giving up: the band may sit in a local minimum; restart it from the
      // global path.
      teb_->Reset();
      goal_->band_reset = true;
    }
    geometry_msgs::Twist cmd;
    cmd.linear.x = r.cmd.vx;
    cmd.linear.y = r.cmd.vy;
    cmd.angular.z = r.cmd.wz;
    cmd_pub_.publish(cmd);
    std::vector<Eigen::Vector2d> band;
    for (const Pose2& p : teb_->band().poses) band.emplace_back(p.x, p.y);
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
    grid::GridMap costs;
    costs.width = costmap_->width();
    costs.height = costmap_->height();
    costs.resolution_m = costmap_->resolution_m();
    costs.origin_x_m = costmap_->origin_x_m();
    costs.origin_y_m = costmap_->origin_y_m();
    costs.cells = costmap_->ToOccupancy();
    costmap_pub_.publish(ros_bridge::ToOccupancyGrid(costs, map_frame_, stamp));
  }

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  MoveBaseServer server_;
  std::mutex mutex_;
  std::unique_ptr<nav::Costmap> costmap_;
  std::unique_ptr<nav::AStarPlanner> astar_;
  std::unique_ptr<nav::teb::TebPlanner> teb_;
  nav::PathSmootherOptions smoother_;
  nav::OmplOptions ompl_;
  std::string global_planner_ = "astar";
  ros::Publisher cmd_pub_, global_plan_pub_, local_plan_pub_, costmap_pub_, ack_pub_;
  ros::Subscriber map_sub_, scan_sub_, odom_sub_, bumper_sub_;
  ros::Timer timer_;
  std::optional<ActiveGoal> goal_;
  Twist2 velocity_;
  bool have_map_ = false;
  bool bumped_ = false;
  ros::Time last_costmap_pub_;
  double controller_hz_ = 10.0, replan_period_s_ = 1.0, stuck_timeout_s_ = 15.0;
  double stuck_min_progress_m_ = 0.1, goal_timeout_s_ = 120.0, collision_abort_s_ = 3.0;
  double costmap_period_s_ = 1.0;
  bool control_on_scan_ = false, abort_on_bumper_ = true, use_scan_obstacles_ = true;
  std::string map_frame_ = "map", base_frame_ = "base_link";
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
