#pragma once
// The simulator core: a holonomic robot in a Bullet collision world with a 2D lidar, bumpers,
// drifting odometry and ground truth, stepped at a fixed physics rate in simulated time.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/grid/world.hpp"
#include "explore/sim/box_ray_caster.hpp"
#include "explore/sim/collision_world.hpp"
#include "explore/sim/robot_model.hpp"

namespace explore::sim {

/// Physical limits of the base (the motor controllers), body frame. The planner's own limits
/// (config/nav.yaml) should lie within these.
struct MotionOptions {
  double max_vel_x_mps = 1.0;        ///< |vx| cap, m/s
  double max_vel_y_mps = 1.0;        ///< |vy| cap, m/s
  double max_vel_theta_radps = 3.1;  ///< |wz| cap, rad/s
  double acc_lim_x_mps2 = 1.6;       ///< |dvx/dt| cap, m/s^2
  double acc_lim_y_mps2 = 1.4;       ///< |dvy/dt| cap, m/s^2
  double acc_lim_theta_radps2 = 2.6; ///< |dwz/dt| cap, rad/s^2
  double cmd_timeout_s = 0.5;        ///< stop when no command arrived for this long (sim time)
};

/// Odometry drift: zero-mean Gaussian errors added to each physics step's motion, with standard
/// deviations proportional to that step's motion (like AMCL's omni model alphas).
struct OdometryNoiseOptions {
  double trans_stddev_per_m = 0.02;   ///< translation error per metre travelled
  double rot_stddev_per_rad = 0.02;   ///< heading error per radian turned
  double rot_stddev_per_m = 0.01;     ///< heading error (rad) per metre travelled
};

/// All options of the simulator core (config/sim.yaml and config/robot.yaml).
struct SimulatorOptions {
  RobotModel robot;
  MotionOptions motion;
  OdometryNoiseOptions odometry;
  double physics_rate_hz = 80.0;     ///< physics steps per simulated second; a multiple of the lidar rate
  double bin_size_m = 0.5;           ///< bin edge of the lidar's ray-casting grid
  double start_clearance_m = 0.25;   ///< free distance around random start poses
  bool unknown_is_obstacle = true;   ///< unknown world cells are solid
  uint64_t seed = 0;                 ///< seeds lidar noise, odometry noise and random starts
};

/// One lidar scan, laser_link frame, in sensor_msgs/LaserScan terms.
struct LaserScan {
  double stamp_s = 0.0;              ///< simulated time of the scan
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double range_min_m = 0.0;
  double range_max_m = 0.0;
  std::vector<float> ranges_m;       ///< +inf: no return within range_max; -inf: below range_min
};

/// Contact state of the bumpers.
struct BumperState {
  bool front = false;
  bool rear = false;
  bool any() const { return front || rear; }
};

/// How Reset picks the start pose.
enum class StartMode {
  kWorldDefault,  ///< the world's first start pose, else random
  kFixed,         ///< the pose given to Reset
  kList,          ///< the world's start poses in turn
  kRandom,        ///< a random free pose with start_clearance_m, inside start_region if set
};

/// Thrown for a start pose that cannot be used (in collision, outside the map).
class ResetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Simulator {
 public:
  Simulator(grid::World world, SimulatorOptions options);
  ~Simulator();

  /// Replaces the world and resets the robot to its default start.
  void LoadWorld(grid::World world);

  /// Puts the robot at a start pose with zero velocity and restarts odometry at the odom origin.
  /// seed >= 0 reseeds every random generator first. Returns the ground-truth start pose.
  Pose2 Reset(StartMode mode, const Pose2& pose = {}, int64_t seed = -1);

  /// Sets the commanded body twist (m/s, rad/s); it holds until cmd_timeout_s of sim time.
  void SetCommand(const Twist2& cmd);

  /// Advances one physics step. Returns true when a lidar scan was taken at the new time.
  bool Step();

  /// Steps until the next scan is taken; returns the number of physics steps.
  int StepToNextScan();

  double time_s() const { return static_cast<double>(tick_) * dt_; }
  double dt_s() const { return dt_; }
  int64_t tick() const { return tick_; }
  int steps_per_scan() const { return steps_per_scan_; }

  const Pose2& ground_truth() const { return true_pose_; }   ///< base_link in world
  const Pose2& odom_pose() const { return odom_pose_; }      ///< base_link in odom
  const Twist2& velocity() const { return velocity_; }       ///< actual body twist
  const BumperState& bumper() const { return bumper_; }
  bool collided() const { return bumper_.any(); }             ///< contact in the last step
  int64_t collision_count() const { return collision_count_; } ///< steps with new contact since reset
  double distance_travelled_m() const { return travelled_m_; }  ///< true path length since reset
  double rotation_travelled_rad() const { return rotated_rad_; } ///< true |turn| since reset
  const LaserScan& last_scan() const { return scan_; }
  const grid::World& world() const { return world_; }
  const SimulatorOptions& options() const { return options_; }
  const BoxRayCaster& ray_caster() const { return *caster_; }

  /// Casts a scan from the current ground-truth pose now (also used by Step).
  void TakeScan(LaserScan* scan);

  /// True when the robot body fits at pose with margin_m to spare.
  bool PoseIsFree(const Pose2& pose, double margin_m = 0.0) const;

 private:
  void BuildWorld();
  Pose2 RandomFreePose();
  void IntegrateMotion();

  grid::World world_;
  SimulatorOptions options_;
  std::unique_ptr<BoxRayCaster> caster_;
  std::unique_ptr<CollisionWorld> collision_;
  std::mt19937_64 rng_;
  double dt_ = 0.0;
  int steps_per_scan_ = 1;
  int64_t tick_ = 0;
  int64_t reset_tick_ = 0;  // tick of the last reset; scans fall a whole number of periods on
  double last_cmd_time_s_ = -1e9;
  Twist2 cmd_;
  Twist2 velocity_;
  Pose2 true_pose_;
  Pose2 odom_pose_;
  BumperState bumper_;
  int64_t collision_count_ = 0;
  double travelled_m_ = 0.0;
  double rotated_rad_ = 0.0;
  size_t next_list_start_ = 0;
  LaserScan scan_;
};

}  // namespace explore::sim
