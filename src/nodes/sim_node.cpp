// explore_sim: the ROS bridge of the simulator core (src/sim). All physics lives in the core;
// this node only translates parameters, messages, services and time.
#include <explore/Bumper.h>
#include <explore/LoadWorld.h>
#include <explore/Odometer.h>
#include <explore/ResetSim.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Header.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "explore/grid/world.hpp"
#include "explore/sim/simulator.hpp"
#include "param_reader.hpp"
#include "ros_conversions.hpp"

namespace explore {
namespace {

using ros_bridge::ParamReader;
using ros_bridge::QuaternionOf;

sim::SimulatorOptions ReadOptions(const ros::NodeHandle& nh, ParamReader& r) {
  sim::SimulatorOptions o;
  o.robot = ros_bridge::ReadRobotModel(nh);
  // Simulator: private parameters, config/sim.yaml.
  auto& m = o.motion;
  EXPLORE_READ(r, "motion/", m, max_vel_x_mps);
  EXPLORE_READ(r, "motion/", m, max_vel_y_mps);
  EXPLORE_READ(r, "motion/", m, max_vel_theta_radps);
  EXPLORE_READ(r, "motion/", m, acc_lim_x_mps2);
  EXPLORE_READ(r, "motion/", m, acc_lim_y_mps2);
  EXPLORE_READ(r, "motion/", m, acc_lim_theta_radps2);
  EXPLORE_READ(r, "motion/", m, cmd_timeout_s);
  auto& n = o.odometry;
  EXPLORE_READ(r, "odometry/", n, trans_stddev_per_m);
  EXPLORE_READ(r, "odometry/", n, rot_stddev_per_rad);
  EXPLORE_READ(r, "odometry/", n, rot_stddev_per_m);
  EXPLORE_READ(r, "", o, physics_rate_hz);
  EXPLORE_READ(r, "", o, bin_size_m);
  EXPLORE_READ(r, "", o, start_clearance_m);
  EXPLORE_READ(r, "", o, unknown_is_obstacle);
  int seed = 0;
  r.Read("seed", &seed);
  o.seed = static_cast<uint64_t>(seed);
  return o;
}

bool ParseStartMode(const std::string& s, sim::StartMode* mode) {
  static const std::map<std::string, sim::StartMode> kModes{
      {"", sim::StartMode::kWorldDefault},
      {"default", sim::StartMode::kWorldDefault},
      {"fixed", sim::StartMode::kFixed},
      {"list", sim::StartMode::kList},
      {"random", sim::StartMode::kRandom}};
  const auto it = kModes.find(s);
  if (it == kModes.end()) return false;
  *mode = it->second;
  return true;
}

class SimNode {
 public:
  SimNode() : pnh_("~") {
    ParamReader r(pnh_);
    std::string world_path;
    r.Read("world", &world_path);
    if (world_path.empty()) {
      throw std::runtime_error("parameter ~world (path to a world YAML) is required");
    }
    r.Read("real_time_factor", &real_time_factor_);
    r.Read("odom_rate_hz", &odom_rate_hz_);
    r.Read("lockstep_ack_timeout_s", &ack_timeout_s_);
    r.Read("min_scan_subscribers", &min_scan_subscribers_);
    r.Read("frames/world", &world_frame_);
    r.Read("frames/odom", &odom_frame_);
    r.Read("frames/base", &base_frame_);
    r.Read("frames/laser", &laser_frame_);
    r.Read("frames/map", &map_frame_);
    r.Read("fake_localization", &fake_localization_);
    std::string start_mode;
    r.Read("start_mode", &start_mode);
    if (!ParseStartMode(start_mode, &start_mode_)) {
      throw std::runtime_error("~start_mode must be one of '', default, fixed, list, random");
    }
    std::vector<std::string> ack_topics;
    r.Read("lockstep_ack_topics", &ack_topics);
    r.Read("reset_services", &reset_services_);
    r.Read("lockstep_command_topic", &command_topic_);
    const sim::SimulatorOptions options = ReadOptions(nh_, r);
    r.RequireAllUsed("config/sim.yaml");

    sim_ = std::make_unique<sim::Simulator>(grid::LoadWorld(world_path), options);
    if (start_mode_ != sim::StartMode::kWorldDefault) sim_->Reset(start_mode_);
    odom_every_ = std::max(1, static_cast<int>(std::lround(sim_->options().physics_rate_hz /
                                                           std::max(odom_rate_hz_, 1e-3))));

    // Large publisher queues: in lockstep a burst must queue, not drop, on our side.
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 100);
    scan_pub_ = nh_.advertise<sensor_msgs::LaserScan>("scan", 100);
    odom_pub_ = nh_.advertise<nav_msgs::Odometry>("odom", 100);
    truth_pub_ = nh_.advertise<nav_msgs::Odometry>("ground_truth", 100);
    bumper_pub_ = nh_.advertise<explore::Bumper>("bumper", 100);
    odometer_pub_ = pnh_.advertise<explore::Odometer>("odometer", 100);
    // Latched: a node whose subscription connects just after an episode's first reset (the
    // decision node resets at once at startup) still learns of it; explore_nav, holding sim
    // time between goals, would otherwise let the graph run free until the first result.
    reset_pub_ = pnh_.advertise<std_msgs::Header>("reset", 10, true);
    if (fake_localization_) {
      map_pub_ = nh_.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
      PublishWorldMap();
    }
    for (const std::string& topic : ack_topics) {
      acks_[topic] = -1.0;
      ack_subs_.push_back(nh_.subscribe<std_msgs::Header>(
          topic, 10,
          [this, topic](const std_msgs::Header::ConstPtr& h) { RecordAck(topic, h->stamp); }));
    }
    if (!command_topic_.empty()) {
      // An ack that carries the command: set before the acker's scan is released, so the
      // steps after it use it whatever the connections' timing; that node's /cmd_vel is then
      // not read.
      acks_[command_topic_] = -1.0;
      ack_subs_.push_back(nh_.subscribe<geometry_msgs::TwistStamped>(
          command_topic_, 10,
          [this](const ros::MessageEvent<geometry_msgs::TwistStamped const>& event) {
            const geometry_msgs::TwistStamped& m = *event.getMessage();
            {
              std::lock_guard<std::mutex> lock(sim_mutex_);
              command_node_ = event.getPublisherName();
            }
            SetCommand(m.twist);
            RecordAck(command_topic_, m.header.stamp);
          },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
    }
    cmd_sub_ = nh_.subscribe("cmd_vel", 10, &SimNode::OnCmdVel, this);
    reset_srv_ = pnh_.advertiseService("reset", &SimNode::OnReset, this);
    load_srv_ = pnh_.advertiseService("load_world", &SimNode::OnLoadWorld, this);
    ROS_INFO("explore_sim: world %s, %d boxes, %s, lidar %d beams at %.1f Hz",
             sim_->world().yaml_path.c_str(), static_cast<int>(sim_->ray_caster().boxes().size()),
             real_time_factor_ > 0.0 ? "real-time mode" : "lockstep mode",
             sim_->options().robot.lidar.num_beams, sim_->options().robot.lidar.rate_hz);
  }

  void Run() {
    ros::AsyncSpinner spinner(2);
    spinner.start();
    // Lockstep starts once every ack can arrive: an ack sent before its connection is up is
    // lost, and the first scan would wait out the ack timeout.
    const auto min_subscribers = static_cast<uint32_t>(std::max(0, min_scan_subscribers_));
    auto acks_connected = [this] {
      if (real_time_factor_ > 0.0) return true;
      return std::all_of(ack_subs_.begin(), ack_subs_.end(),
                         [](const ros::Subscriber& s) { return s.getNumPublishers() > 0; });
    };
    while (ros::ok() && (scan_pub_.getNumSubscribers() < min_subscribers || !acks_connected())) {
      ROS_INFO_THROTTLE(10.0, "explore_sim: waiting for %u subscribers of /scan and a publisher "
                        "of every lockstep ack topic", min_subscribers);
      PublishClock(sim_->time_s());
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    auto wall_start = std::chrono::steady_clock::now();
    double sim_start = sim_->time_s();
    while (ros::ok()) {
      bool scanned = false, bumper_changed = false;
      double now = 0.0;
      {
        std::lock_guard<std::mutex> lock(sim_mutex_);
        if (reset_epoch_ != seen_epoch_) {
          // A reset or world load: restart the real-time pacing from here.
          seen_epoch_ = reset_epoch_;
          wall_start = std::chrono::steady_clock::now();
          sim_start = sim_->time_s();
        }
        const bool touching = sim_->bumper().any();
        scanned = sim_->Step();
        bumper_changed = touching != sim_->bumper().any();
        now = sim_->time_s();
        PublishClock(now);
        if (scanned || sim_->tick() % odom_every_ == 0) PublishOdometry(ros::Time(now));
        if (scanned || bumper_changed) PublishBumper(ros::Time(now));
        if (scanned) {
          PublishScan(ros::Time(now));
          last_scan_s_ = now;
        }
      }
      if (scanned) AwaitAcks(now, "");
      if (real_time_factor_ > 0.0) {
        const auto due = wall_start + std::chrono::duration<double>((now - sim_start) /
                                                                     real_time_factor_);
        std::this_thread::sleep_until(due);
      }
    }
    spinner.stop();
  }

 private:
  void PublishClock(double t) {
    rosgraph_msgs::Clock c;
    c.clock = ros::Time(t);
    clock_pub_.publish(c);
  }

  // Testing without SLAM: the world map as /map and the exact map->odom correction.
  void PublishWorldMap() {
    map_pub_.publish(
        ros_bridge::ToOccupancyGrid(sim_->world().map, map_frame_, ros::Time(sim_->time_s())));
  }

  void PublishOdometry(const ros::Time& stamp) {
    const Pose2& p = sim_->odom_pose();
    const Twist2& v = sim_->velocity();
    if (fake_localization_) {
      const Pose2 correction = Compose(sim_->ground_truth(), Between(p, Pose2{}));
      tf_.sendTransform(ros_bridge::TransformOf(correction, map_frame_, odom_frame_, stamp));
    }
    const geometry_msgs::TransformStamped tf =
        ros_bridge::TransformOf(p, odom_frame_, base_frame_, stamp);
    tf_.sendTransform(tf);

    nav_msgs::Odometry odom;
    odom.header = tf.header;
    odom.child_frame_id = base_frame_;
    odom.pose.pose.position.x = p.x;
    odom.pose.pose.position.y = p.y;
    odom.pose.pose.orientation = tf.transform.rotation;
    odom.twist.twist.linear.x = v.vx;
    odom.twist.twist.linear.y = v.vy;
    odom.twist.twist.angular.z = v.wz;
    odom_pub_.publish(odom);

    const Pose2& g = sim_->ground_truth();
    nav_msgs::Odometry truth = odom;
    truth.header.frame_id = world_frame_;
    truth.pose.pose.position.x = g.x;
    truth.pose.pose.position.y = g.y;
    truth.pose.pose.orientation = QuaternionOf(g.yaw);
    truth_pub_.publish(truth);

    explore::Odometer meter;
    meter.header.stamp = stamp;
    meter.header.frame_id = world_frame_;
    meter.distance_m = sim_->distance_travelled_m();
    meter.rotation_rad = sim_->rotation_travelled_rad();
    odometer_pub_.publish(meter);
  }

  void PublishBumper(const ros::Time& stamp) {
    explore::Bumper b;
    b.header.stamp = stamp;
    b.header.frame_id = base_frame_;
    b.front = sim_->bumper().front;
    b.rear = sim_->bumper().rear;
    bumper_pub_.publish(b);
  }

  void PublishScan(const ros::Time& stamp) {
    const sim::LaserScan& s = sim_->last_scan();
    sensor_msgs::LaserScan msg;
    msg.header.stamp = stamp;
    msg.header.frame_id = laser_frame_;
    msg.angle_min = static_cast<float>(s.angle_min_rad);
    msg.angle_increment = static_cast<float>(s.angle_increment_rad);
    msg.angle_max = static_cast<float>(s.angle_min_rad +
                                       s.angle_increment_rad * (s.ranges_m.size() - 1));
    msg.time_increment = 0.0f;  // all beams are cast at the stamp
    msg.scan_time = static_cast<float>(1.0 / sim_->options().robot.lidar.rate_hz);
    msg.range_min = static_cast<float>(s.range_min_m);
    msg.range_max = static_cast<float>(s.range_max_m);
    msg.ranges = s.ranges_m;
    scan_pub_.publish(msg);
  }

  void RecordAck(const std::string& topic, const ros::Time& stamp) {
    std::lock_guard<std::mutex> lock(ack_mutex_);
    acks_[topic] = std::max(acks_[topic], stamp.toSec());
    ack_cv_.notify_all();
  }

  // Lockstep: hold simulated time until every ack topic but `except` has processed the scan
  // at `stamp`, or a reset or world load (an acker holding time between goals lets it go on
  // ~reset).
  void AwaitAcks(double stamp, const std::string& except) {
    if (real_time_factor_ > 0.0 || acks_.empty()) return;
    std::unique_lock<std::mutex> lock(ack_mutex_);
    const int64_t epoch = reset_epoch_;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(ack_timeout_s_);
    auto all_acked = [&] {
      for (const auto& [topic, t] : acks_) {
        if (topic != except && t < stamp - 1e-9) return false;
      }
      return true;
    };
    while (ros::ok() && !all_acked() && reset_epoch_ == epoch) {
      if (ack_cv_.wait_until(lock, deadline) == std::cv_status::timeout) {
        for (const auto& [topic, t] : acks_) {
          if (topic != except && t < stamp - 1e-9) {
            ROS_WARN_THROTTLE(5.0, "explore_sim: no ack on %s for the scan at %.3f s after %.1f s"
                              "; continuing", topic.c_str(), stamp, ack_timeout_s_);
          }
        }
        return;
      }
    }
  }

  // A node that sends its commands with its acks (lockstep_command_topic) is not heard here:
  // its /cmd_vel can arrive after the simulator stepped on with a newer one.
  void OnCmdVel(const ros::MessageEvent<geometry_msgs::Twist const>& event) {
    {
      std::lock_guard<std::mutex> lock(sim_mutex_);
      if (event.getPublisherName() == command_node_) return;
    }
    SetCommand(*event.getMessage());
  }

  void SetCommand(const geometry_msgs::Twist& cmd) {
    if (!std::isfinite(cmd.linear.x) || !std::isfinite(cmd.linear.y) ||
        !std::isfinite(cmd.angular.z)) {
      ROS_WARN_THROTTLE(5.0, "explore_sim: non-finite command ignored; stopping");
    }
    std::lock_guard<std::mutex> lock(sim_mutex_);
    sim_->SetCommand({cmd.linear.x, cmd.linear.y, cmd.angular.z});
  }

  // After a reset or world load, under sim_mutex_: the real-time pacing restarts, the lockstep
  // wait ends, and ~reset says so (stamped with the sim time).
  void AnnounceReset() {
    std_msgs::Header h;
    h.stamp = ros::Time(sim_->time_s());
    reset_pub_.publish(h);
    std::lock_guard<std::mutex> lock(ack_mutex_);
    ++reset_epoch_;
    ack_cv_.notify_all();
  }

  bool OnReset(explore::ResetSim::Request& req, explore::ResetSim::Response& res) {
    sim::StartMode mode;
    if (!ParseStartMode(req.mode, &mode)) {
      res.success = false;
      res.message = "unknown mode '" + req.mode + "' (use '', fixed, list or random)";
      return true;
    }
    // The last scan before the reset belongs to the old episode: the nodes reset within it (the
    // SLAM) finish it first, or one still on its way would open their new session, or not,
    // by the connections' timing. The command acker is not waited for: it may be holding sim
    // time between goals, which the reset ends.
    std::unique_lock<std::mutex> lock(sim_mutex_);
    for (double stamp = -1.0; stamp != last_scan_s_;) {
      stamp = last_scan_s_;
      lock.unlock();
      if (stamp >= 0.0) AwaitAcks(stamp, command_topic_);
      lock.lock();
    }
    try {
      const Pose2 p = sim_->Reset(mode, {req.pose.x, req.pose.y, req.pose.theta}, req.seed);
      res.pose.x = p.x;
      res.pose.y = p.y;
      res.pose.theta = p.yaw;
      res.success = true;
      res.message = "reset";
      PublishOdometry(ros::Time(sim_->time_s()));
      // Within the reset, while the loop waits on sim_mutex_: no scan comes in between.
      for (const std::string& name : reset_services_) {
        std_srvs::Empty call;
        if (!ros::service::call(name, call)) {
          ROS_WARN("explore_sim: reset: calling %s failed", name.c_str());
        }
      }
      AnnounceReset();
    } catch (const std::exception& e) {
      res.success = false;
      res.message = e.what();
    }
    return true;
  }

  bool OnLoadWorld(explore::LoadWorld::Request& req, explore::LoadWorld::Response& res) {
    try {
      grid::World world = grid::LoadWorld(req.path);
      std::lock_guard<std::mutex> lock(sim_mutex_);
      sim_->LoadWorld(std::move(world));
      if (fake_localization_) PublishWorldMap();
      AnnounceReset();
      res.success = true;
      res.message = "loaded " + sim_->world().yaml_path;
    } catch (const std::exception& e) {
      res.success = false;
      res.message = e.what();
    }
    return true;
  }

  ros::NodeHandle nh_;
  ros::NodeHandle pnh_;
  std::unique_ptr<sim::Simulator> sim_;
  std::mutex sim_mutex_;
  ros::Publisher clock_pub_, scan_pub_, odom_pub_, truth_pub_, bumper_pub_, map_pub_;
  ros::Publisher odometer_pub_, reset_pub_;
  ros::Subscriber cmd_sub_;
  std::vector<ros::Subscriber> ack_subs_;
  ros::ServiceServer reset_srv_, load_srv_;
  tf2_ros::TransformBroadcaster tf_;
  std::mutex ack_mutex_;
  std::condition_variable ack_cv_;
  std::map<std::string, double> acks_;
  std::vector<std::string> reset_services_;
  std::string command_topic_;  // lockstep_command_topic
  std::string command_node_;  // publisher of lockstep_command_topic, under sim_mutex_
  double last_scan_s_ = -1.0;  // stamp of the latest scan published, under sim_mutex_
  double real_time_factor_ = 0.0;
  double odom_rate_hz_ = 40.0;
  double ack_timeout_s_ = 5.0;
  int min_scan_subscribers_ = 0;
  int odom_every_ = 2;
  // Resets and world loads: written under sim_mutex_ and ack_mutex_, so either lock reads it.
  int64_t reset_epoch_ = 0, seen_epoch_ = 0;
  sim::StartMode start_mode_ = sim::StartMode::kWorldDefault;
  std::string world_frame_ = "world", odom_frame_ = "odom", base_frame_ = "base_link";
  std::string laser_frame_ = "laser_link", map_frame_ = "map";
  bool fake_localization_ = false;
};

}  // namespace
}  // namespace explore

int main(int argc, char** argv) {
  ros::init(argc, argv, "explore_sim");
  try {
    explore::SimNode node;
    node.Run();
  } catch (const std::exception& e) {
    // stderr directly: the node exits before rosconsole would flush.
    std::cerr << "explore_sim: " << e.what() << std::endl;
    ROS_FATAL("explore_sim: %s", e.what());
    return 1;
  }
  return 0;
}
