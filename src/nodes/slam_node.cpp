// explore_slam: the ROS bridge of the SLAM core (src/slam): /scan and tf odom->base_link in,
// /map, tf map->odom, ~pose and ~graph out. All mapping lives in the core.
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Header.h>
#include <std_srvs/Empty.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <iostream>
#include <mutex>
#include <set>
#include <string>

#include "explore/slam/slam.hpp"
#include "param_reader.hpp"
#include "ros_conversions.hpp"

namespace explore {
namespace {

using ros_bridge::ParamReader;
using ros_bridge::PoseOf;
using ros_bridge::QuaternionOf;


void ReadMatcher(ParamReader& r, const std::string& p, slam::CorrelativeScanMatcherOptions& m) {
  EXPLORE_READ(r, p, m, search_window_m);
  EXPLORE_READ(r, p, m, search_angle_rad);
  EXPLORE_READ(r, p, m, resolution_m);
  EXPLORE_READ(r, p, m, coarse_factor);
  EXPLORE_READ(r, p, m, coarse_angle_step_rad);
  EXPLORE_READ(r, p, m, fine_angle_step_rad);
  EXPLORE_READ(r, p, m, smear_sigma_m);
  EXPLORE_READ(r, p, m, coarse_point_spacing_m);
  EXPLORE_READ(r, p, m, fine_point_spacing_m);
  EXPLORE_READ(r, p, m, num_coarse_candidates);
  EXPLORE_READ(r, p, m, distance_penalty_gain);
  EXPLORE_READ(r, p, m, distance_variance_penalty_m2);
  EXPLORE_READ(r, p, m, min_distance_penalty);
  EXPLORE_READ(r, p, m, angle_penalty_gain);
  EXPLORE_READ(r, p, m, angle_variance_penalty_rad2);
  EXPLORE_READ(r, p, m, min_angle_penalty);
  EXPLORE_READ(r, p, m, covariance_response_drop);
  EXPLORE_READ(r, p, m, unconstrained_spread_fraction);
  EXPLORE_READ(r, p, m, min_position_variance_m2);
  EXPLORE_READ(r, p, m, min_yaw_variance_rad2);
  EXPLORE_READ(r, p, m, refine);
  EXPLORE_READ(r, p, m, refine_translation_weight);
  EXPLORE_READ(r, p, m, refine_rotation_weight);
  EXPLORE_READ(r, p, m, refine_max_iterations);
  EXPLORE_READ(r, p, m, refine_step_tolerance);
  EXPLORE_READ(r, p, m, refine_point_spacing_m);
  EXPLORE_READ(r, p, m, branch_and_bound);
}

slam::SlamOptions ReadSlamOptions(ParamReader& r) {
  slam::SlamOptions o;
  EXPLORE_READ(r, "scan/", o.scan, min_range_m);
  EXPLORE_READ(r, "scan/", o.scan, max_range_m);
  EXPLORE_READ(r, "scan/", o.scan, miss_range_m);
  EXPLORE_READ(r, "scan/", o.scan, decimation);
  EXPLORE_READ(r, "keyframes/", o.keyframes, min_travel_distance_m);
  EXPLORE_READ(r, "keyframes/", o.keyframes, min_travel_heading_rad);
  ReadMatcher(r, "sequential_matcher/", o.sequential_matcher);
  ReadMatcher(r, "loop_matcher/", o.loop_matcher);
  ReadMatcher(r, "tracking_matcher/", o.tracking_matcher);
  EXPLORE_READ(r, "pose_graph/", o.pose_graph, max_iterations);
  EXPLORE_READ(r, "pose_graph/", o.pose_graph, loop_huber_scale);
  EXPLORE_READ(r, "pose_graph/", o.pose_graph, function_tolerance);
  EXPLORE_READ(r, "mapper/", o.mapper, hit_log_odds);
  EXPLORE_READ(r, "mapper/", o.mapper, miss_log_odds);
  EXPLORE_READ(r, "mapper/", o.mapper, min_log_odds);
  EXPLORE_READ(r, "mapper/", o.mapper, max_log_odds);
  EXPLORE_READ(r, "mapper/", o.mapper, free_log_odds_threshold);
  EXPLORE_READ(r, "mapper/", o.mapper, padding_m);
  EXPLORE_READ(r, "", o, min_scan_points);
  EXPLORE_READ(r, "", o, scan_buffer_distance_m);
  EXPLORE_READ(r, "", o, scan_buffer_size);
  EXPLORE_READ(r, "", o, scan_buffer_slack_keyframes);
  EXPLORE_READ(r, "", o, scan_buffer_margin_m);
  EXPLORE_READ(r, "", o, track_scans);
  EXPLORE_READ(r, "", o, min_tracking_response);
  EXPLORE_READ(r, "", o, min_sequential_response);
  EXPLORE_READ(r, "", o, sequential_narrow_first);
  EXPLORE_READ(r, "", o, odometry_translation_stddev_m);
  EXPLORE_READ(r, "", o, odometry_rotation_stddev_rad);
  EXPLORE_READ(r, "", o, link_near_chains);
  EXPLORE_READ(r, "", o, link_max_distance_m);
  EXPLORE_READ(r, "", o, link_min_response);
  EXPLORE_READ(r, "", o, link_min_chain_size);
  EXPLORE_READ(r, "", o, link_max_chains);
  EXPLORE_READ(r, "", o, link_optimize_min_correction_m);
  EXPLORE_READ(r, "", o, close_loops);
  EXPLORE_READ(r, "", o, loop_search_max_distance_m);
  EXPLORE_READ(r, "", o, loop_min_chain_size);
  EXPLORE_READ(r, "", o, loop_min_response_coarse);
  EXPLORE_READ(r, "", o, loop_max_position_stddev_coarse_m);
  EXPLORE_READ(r, "", o, loop_min_response_fine);
  EXPLORE_READ(r, "", o, loop_max_mahalanobis);
  return o;
}

class SlamNode {
 public:
  SlamNode() : pnh_("~") {
    ParamReader reader(pnh_);
    options_ = ReadSlamOptions(reader);
    reader.Read("map_update_interval_s", &map_update_interval_s_);
    reader.Read("map_resolution_m", &map_resolution_m_);
    reader.Read("transform_publish_period_s", &tf_period_s_);
    reader.Read("frames/map", &map_frame_);
    reader.Read("frames/odom", &odom_frame_);
    reader.Read("frames/base", &base_frame_);
    reader.RequireAllUsed("config/slam.yaml");
    slam_ = std::make_unique<slam::Slam>(options_);

    map_pub_ = nh_.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
    pose_pub_ = pnh_.advertise<geometry_msgs::PoseStamped>("pose", 10);
    graph_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("graph", 1, true);
    ack_pub_ = pnh_.advertise<std_msgs::Header>("scan_ack", 10);
    // Scans wait here until odom -> laser is known at their stamp: blocking on tf with a
    // timeout would deadlock a lockstep simulator, whose clock waits for our ack. This node
    // feeds its own tf buffer on its one callback thread and retries the waiting scans after
    // every tf message. (tf2_ros::MessageFilter loses a scan whose transform lands between its
    // request and its queueing: the scan then waited for a tf that lockstep holds back until
    // the simulator's ack timeout.)
    scan_sub_ = nh_.subscribe("scan", 10, &SlamNode::OnScan, this);
    tf_sub_ = nh_.subscribe<tf2_msgs::TFMessage>(
        "/tf", 100,
        [this](const ros::MessageEvent<tf2_msgs::TFMessage const>& e) { OnTf(e, false); });
    tf_static_sub_ = nh_.subscribe<tf2_msgs::TFMessage>(
        "/tf_static", 100,
        [this](const ros::MessageEvent<tf2_msgs::TFMessage const>& e) { OnTf(e, true); });
    reset_srv_ = pnh_.advertiseService("reset", &SlamNode::OnReset, this);
    if (tf_period_s_ > 0.0) {
      tf_timer_ = nh_.createTimer(ros::Duration(tf_period_s_), [this](const ros::TimerEvent&) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (has_scan_) PublishTransform(ros::Time::now());
      });
    }
    ROS_INFO("explore_slam: map every %.1f s at %.3f m", map_update_interval_s_,
             map_resolution_m_);
  }

 private:
  void OnScan(const sensor_msgs::LaserScan::ConstPtr& msg) {
    waiting_.push_back(msg);
    if (waiting_.size() > kMaxWaitingScans) {
      ROS_WARN_THROTTLE(5.0, "explore_slam: no tf %s -> %s for %zu scans; the oldest skipped",
                        odom_frame_.c_str(), msg->header.frame_id.c_str(), waiting_.size());
      Ack(waiting_.front()->header.stamp);
      waiting_.pop_front();
    }
    ProcessWaitingScans();
  }

  // What tf2_ros::TransformListener does, on this thread: a clock that jumps back (a bag
  // looped, a simulator restarted) clears the buffer.
  void OnTf(const ros::MessageEvent<tf2_msgs::TFMessage const>& event, bool is_static) {
    const ros::Time now = ros::Time::now();
    if (now < last_tf_update_) {
      ROS_WARN("explore_slam: time jumped back; tf buffer cleared");
      tf_buffer_.clear();
    }
    last_tf_update_ = now;
    for (const auto& t : event.getMessage()->transforms) {
      try {
        tf_buffer_.setTransform(t, event.getPublisherName(), is_static);
      } catch (const tf2::TransformException& e) {
        ROS_WARN_THROTTLE(5.0, "explore_slam: bad transform from %s: %s",
                          event.getPublisherName().c_str(), e.what());
      }
    }
    ProcessWaitingScans();
  }

  // In stamp order; tf comes in time order, so a scan that cannot be transformed while a later
  // one can never will be (older than the buffer, or its odometry was lost).
  void ProcessWaitingScans() {
    while (!waiting_.empty()) {
      auto transformable = [this](const sensor_msgs::LaserScan& m) {
        return tf_buffer_.canTransform(odom_frame_, m.header.frame_id, m.header.stamp);
      };
      const sensor_msgs::LaserScan::ConstPtr msg = waiting_.front();
      if (!transformable(*msg)) {
        const bool later = std::any_of(waiting_.begin() + 1, waiting_.end(),
                                       [&](const auto& m) { return transformable(*m); });
        if (!later) return;
        ROS_WARN_THROTTLE(5.0, "explore_slam: no tf %s -> %s for the scan at %.3f s; skipped",
                          odom_frame_.c_str(), msg->header.frame_id.c_str(),
                          msg->header.stamp.toSec());
      } else {
        std::lock_guard<std::mutex> lock(mutex_);
        ProcessScan(*msg);
      }
      waiting_.pop_front();
      Ack(msg->header.stamp);
    }
  }

  // Lockstep: this scan is done.
  void Ack(const ros::Time& stamp) {
    std_msgs::Header ack;
    ack.stamp = stamp;
    ack_pub_.publish(ack);
  }

  void ProcessScan(const sensor_msgs::LaserScan& msg) {
    const ros::Time stamp = msg.header.stamp;
    if (has_scan_ && stamp < last_stamp_) {
      ROS_WARN("explore_slam: time moved back %.3f s (a reset or a replayed bag): starting over",
               (last_stamp_ - stamp).toSec());
      ResetLocked();
      reset_at_ = ros::Time();
    }
    // A scan from before a ~reset call (still queued then) belongs to the old session.
    if (stamp <= reset_at_) return;
    if (!has_sensor_pose_) {
      try {
        const auto tf = tf_buffer_.lookupTransform(base_frame_, msg.header.frame_id, stamp);
        options_.sensor_pose = PoseOf(tf);
        slam_ = std::make_unique<slam::Slam>(options_);
        has_sensor_pose_ = true;
      } catch (const tf2::TransformException& e) {
        ROS_WARN_THROTTLE(5.0, "explore_slam: no transform %s -> %s yet: %s", base_frame_.c_str(),
                          msg.header.frame_id.c_str(), e.what());
        return;
      }
    }
    Pose2 odom;
    try {
      const auto tf = tf_buffer_.lookupTransform(odom_frame_, base_frame_, stamp);
      odom = PoseOf(tf);
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "explore_slam: no odometry %s -> %s at the scan: %s",
                        odom_frame_.c_str(), base_frame_.c_str(), e.what());
      return;
    }
    if (!has_scan_) session_start_ = stamp;
    const bool keyframe =
        slam_->AddScan(stamp.toSec(), odom, msg.ranges, msg.angle_min, msg.angle_increment,
                       msg.range_min, msg.range_max);
    has_scan_ = true;
    last_stamp_ = stamp;
    dirty_ = dirty_ || keyframe;
    PublishTransform(stamp);
    geometry_msgs::PoseStamped pose;
    pose.header.stamp = stamp;
    pose.header.frame_id = map_frame_;
    const Pose2 p = slam_->CurrentPose();
    pose.pose.position.x = p.x;
    pose.pose.position.y = p.y;
    pose.pose.orientation = QuaternionOf(p.yaw);
    pose_pub_.publish(pose);
    if (dirty_ && (last_map_.isZero() || (stamp - last_map_).toSec() >= map_update_interval_s_)) {
      PublishMap(stamp);
    }
  }

  // Once per stamp: tf2 drops (and every listener logs) a second map -> odom at the same time.
  // In lockstep the timer can fire more than once at one simulated time, or at a scan's
  // stamp before that scan is done; its correction then reaches tf with the next tick.
  void PublishTransform(const ros::Time& stamp) {
    if (stamp == last_tf_stamp_) return;
    last_tf_stamp_ = stamp;
    tf_broadcaster_.sendTransform(
        ros_bridge::TransformOf(slam_->MapToOdom(), map_frame_, odom_frame_, stamp));
  }

  void PublishMap(const ros::Time& stamp) {
    nav_msgs::OccupancyGrid msg =
        ros_bridge::ToOccupancyGrid(slam_->BuildMap(map_resolution_m_), map_frame_, stamp);
    // map_load_time marks the mapping session (the first scan since start or reset), so a
    // client that reset the SLAM can tell the new session's maps from the old one's.
    msg.info.map_load_time = session_start_;
    map_pub_.publish(msg);
    last_map_ = stamp;
    dirty_ = false;
    if (graph_pub_.getNumSubscribers() > 0) PublishGraph(stamp);
  }

  void PublishGraph(const ros::Time& stamp) {
    const std::vector<Pose2> poses = slam_->KeyframePoses();
    visualization_msgs::MarkerArray markers;
    visualization_msgs::Marker nodes, edges, loops;
    for (auto* m : {&nodes, &edges, &loops}) {
      m->header.stamp = stamp;
      m->header.frame_id = map_frame_;
      m->ns = "pose_graph";
      m->pose.orientation.w = 1.0;
      m->color.a = 1.0;
    }
    nodes.id = 0;
    nodes.type = visualization_msgs::Marker::SPHERE_LIST;
    nodes.scale.x = nodes.scale.y = nodes.scale.z = 0.05;
    nodes.color.b = 1.0;
    edges.id = 1;
    loops.id = 2;
    edges.type = loops.type = visualization_msgs::Marker::LINE_LIST;
    edges.scale.x = 0.01;
    loops.scale.x = 0.02;
    edges.color.r = edges.color.g = edges.color.b = 0.6;
    loops.color.r = 1.0;
    auto point = [](const Pose2& p) {
      geometry_msgs::Point q;
      q.x = p.x;
      q.y = p.y;
      return q;
    };
    for (const Pose2& p : poses) nodes.points.push_back(point(p));
    for (const auto& e : slam_->graph().edges()) {
      if (e.from >= static_cast<int>(poses.size()) || e.to >= static_cast<int>(poses.size())) continue;
      auto& m = e.type == slam::EdgeType::kSequential ? edges : loops;
      m.points.push_back(point(poses[e.from]));
      m.points.push_back(point(poses[e.to]));
    }
    markers.markers = {nodes, edges, loops};
    graph_pub_.publish(markers);
  }

  void ResetLocked() {
    slam_->Reset();
    has_scan_ = false;
    dirty_ = false;
    last_map_ = ros::Time();
    last_stamp_ = ros::Time();
    last_tf_stamp_ = ros::Time();
  }

  bool OnReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    std::lock_guard<std::mutex> lock(mutex_);
    ResetLocked();
    reset_at_ = ros::Time::now();
    ROS_INFO("explore_slam: reset");
    return true;
  }

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  ros::Subscriber tf_sub_, tf_static_sub_;
  ros::Time last_tf_update_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  slam::SlamOptions options_;
  std::unique_ptr<slam::Slam> slam_;
  std::mutex mutex_;
  ros::Publisher map_pub_, pose_pub_, graph_pub_, ack_pub_;
  static constexpr size_t kMaxWaitingScans = 20;
  ros::Subscriber scan_sub_;
  std::deque<sensor_msgs::LaserScan::ConstPtr> waiting_;  // scans without their odometry yet
  ros::ServiceServer reset_srv_;
  ros::Time reset_at_;  // ROS time of the last ~reset call
  ros::Timer tf_timer_;
  double map_update_interval_s_ = 1.0;
  double map_resolution_m_ = 0.05;
  double tf_period_s_ = 0.05;
  std::string map_frame_ = "map", odom_frame_ = "odom", base_frame_ = "base_link";
  bool has_sensor_pose_ = false, has_scan_ = false, dirty_ = false;
  ros::Time last_stamp_, last_map_, session_start_, last_tf_stamp_;
};

}  // namespace
}  // namespace explore

int main(int argc, char** argv) {
  ros::init(argc, argv, "explore_slam");
  try {
    explore::SlamNode node;
    ros::spin();
  } catch (const std::exception& e) {
    // stderr directly: the node exits before rosconsole would flush.
    std::cerr << "explore_slam: " << e.what() << std::endl;
    ROS_FATAL("explore_slam: %s", e.what());
    return 1;
  }
  return 0;
}
