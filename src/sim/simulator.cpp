#include "explore/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace explore::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The robot stops this far before a contact, so the next sweep starts separated.
constexpr double kContactSkin_m = 0.002;

double Clamp(double v, double lim) { return std::clamp(v, -lim, lim); }

// One axis of the base: approach the command under acceleration and velocity caps.
double Approach(double v, double cmd, double acc, double vmax, double dt) {
  return Clamp(v + std::clamp(Clamp(cmd, vmax) - v, -acc * dt, acc * dt), vmax);
}

Pose2 Interpolate(const Pose2& a, const Pose2& b, double f) {
  return {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
          NormalizeAngle(a.yaw + f * NormalizeAngle(b.yaw - a.yaw))};
}

}  // namespace

Simulator::Simulator(grid::World world, SimulatorOptions options)
    : world_(std::move(world)), options_(options), rng_(options.seed) {
  const double rate = options_.physics_rate_hz, scan_rate = options_.robot.lidar.rate_hz;
  if (!(rate > 0.0) || !(scan_rate > 0.0)) {
    throw std::invalid_argument("physics_rate_hz and lidar rate_hz must be positive");
  }
  const double ratio = rate / scan_rate;
  if (std::abs(ratio - std::round(ratio)) > 1e-6 || std::round(ratio) < 1.0) {
    std::ostringstream msg;
    msg << "physics_rate_hz (" << rate << ") must be a whole multiple of the lidar rate_hz ("
        << scan_rate << ")";
    throw std::invalid_argument(msg.str());
  }
  dt_ = 1.0 / rate;
  steps_per_scan_ = static_cast<int>(std::round(ratio));
  BuildWorld();
  Reset(StartMode::kWorldDefault);
}

Simulator::~Simulator() = default;

void Simulator::BuildWorld() {
  std::vector<Box2> boxes =
      grid::MergeBlockingCells(world_.map, options_.unknown_is_obstacle);
  // A frame one cell thick around the map keeps the robot, and every beam, inside it.
  const Box2 b = world_.map.Bounds();
  const double t = world_.map.resolution_m;
  boxes.push_back({b.min_x - t, b.min_y - t, b.max_x + t, b.min_y});
  boxes.push_back({b.min_x - t, b.max_y, b.max_x + t, b.max_y + t});
  boxes.push_back({b.min_x - t, b.min_y, b.min_x, b.max_y});
  boxes.push_back({b.max_x, b.min_y, b.max_x + t, b.max_y});
  collision_ = std::make_unique<CollisionWorld>(boxes, options_.robot.footprint.hull_length_m(),
                                                options_.robot.footprint.hull_width_m());
  caster_ = std::make_unique<BoxRayCaster>(std::move(boxes), options_.bin_size_m);
  next_list_start_ = 0;
}

void Simulator::LoadWorld(grid::World world) {
  world_ = std::move(world);
  BuildWorld();
  Reset(StartMode::kWorldDefault);
}

bool Simulator::PoseIsFree(const Pose2& pose, double margin_m) const {
  const Box2 b = world_.map.Bounds();
  if (pose.x < b.min_x || pose.x > b.max_x || pose.y < b.min_y || pose.y > b.max_y) return false;
  return !collision_->Overlaps(pose, margin_m);
}

Pose2 Simulator::RandomFreePose() {
  const grid::GridMap& map = world_.map;
  std::vector<int> candidates;
  for (int cy = 0; cy < map.height; ++cy) {
    for (int cx = 0; cx < map.width; ++cx) {
      if (map.at(cx, cy) != grid::GridMap::kFree) continue;
      double x, y;
      map.CellCenter(cx, cy, &x, &y);
      if (world_.start_region) {
        const Box2& r = *world_.start_region;
        if (x < r.min_x || x > r.max_x || y < r.min_y || y > r.max_y) continue;
      }
      candidates.push_back(cy * map.width + cx);
    }
  }
  const auto& fp = options_.robot.footprint;
  const double body_radius = 0.5 * std::hypot(fp.hull_length_m(), fp.hull_width_m());
  const double needed = body_radius + options_.start_clearance_m;
  std::uniform_int_distribution<size_t> pick(0, candidates.empty() ? 0 : candidates.size() - 1);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5), yaw(-M_PI, M_PI);
  for (int attempt = 0; !candidates.empty() && attempt < 20000; ++attempt) {
    const int cell = candidates[pick(rng_)];
    double x, y;
    map.CellCenter(cell % map.width, cell / map.width, &x, &y);
    x += jitter(rng_) * map.resolution_m;
    y += jitter(rng_) * map.resolution_m;
    if (caster_->DistanceToNearest(x, y, needed) >= needed) return {x, y, yaw(rng_)};
  }
  std::ostringstream msg;
  msg << world_.yaml_path << ": no free start pose with " << options_.start_clearance_m
      << " m clearance" << (world_.start_region ? " inside start_region" : "");
  throw ResetError(msg.str());
}

Pose2 Simulator::Reset(StartMode mode, const Pose2& pose, int64_t seed) {
  if (seed >= 0) rng_.seed(static_cast<uint64_t>(seed));
  Pose2 start;
  const auto& starts = world_.start_poses;
  switch (mode) {
    case StartMode::kFixed:
      start = pose;
      break;
    case StartMode::kList:
      if (starts.empty()) {
        start = RandomFreePose();
      } else {
        start = starts[next_list_start_++ % starts.size()];
      }
      break;
    case StartMode::kWorldDefault:
      start = starts.empty() ? RandomFreePose() : starts.front();
      break;
    case StartMode::kRandom:
      start = RandomFreePose();
      break;
  }
  start.yaw = NormalizeAngle(start.yaw);
  if (!PoseIsFree(start)) {
    std::ostringstream msg;
    msg << world_.yaml_path << ": start pose (" << start.x << ", " << start.y << ", "
        << start.yaw << ") puts the robot inside a wall or outside the map";
    throw ResetError(msg.str());
  }
  true_pose_ = start;
  // Scans come every steps_per_scan_ ticks from here, whenever the reset falls: an episode
  // does not depend on how long the simulator ran before it.
  reset_tick_ = tick_;
  odom_pose_ = Pose2{};
  velocity_ = Twist2{};
  cmd_ = Twist2{};
  last_cmd_time_s_ = -kInf;
  bumper_ = BumperState{};
  collision_count_ = 0;
  travelled_m_ = 0.0;
  rotated_rad_ = 0.0;
  TakeScan(&scan_);
  return start;
}

void Simulator::SetCommand(const Twist2& cmd) {
  const bool finite = std::isfinite(cmd.vx) && std::isfinite(cmd.vy) && std::isfinite(cmd.wz);
  cmd_ = finite ? cmd : Twist2{};
  last_cmd_time_s_ = time_s();
}

void Simulator::IntegrateMotion() {
  const MotionOptions& m = options_.motion;
  const Twist2 cmd = time_s() - last_cmd_time_s_ > m.cmd_timeout_s ? Twist2{} : cmd_;
  velocity_.vx = Approach(velocity_.vx, cmd.vx, m.acc_lim_x_mps2, m.max_vel_x_mps, dt_);
  velocity_.vy = Approach(velocity_.vy, cmd.vy, m.acc_lim_y_mps2, m.max_vel_y_mps, dt_);
  velocity_.wz = Approach(velocity_.wz, cmd.wz, m.acc_lim_theta_radps2, m.max_vel_theta_radps, dt_);

  const bool was_touching = bumper_.any();
  bumper_ = BumperState{};
  if (velocity_.vx == 0.0 && velocity_.vy == 0.0 && velocity_.wz == 0.0) return;

  // Body-frame motion over the step, integrated at the mid-step heading.
  const double dyaw = velocity_.wz * dt_;
  const double c = std::cos(0.5 * dyaw), s = std::sin(0.5 * dyaw);
  const Pose2 delta{(c * velocity_.vx - s * velocity_.vy) * dt_,
                    (s * velocity_.vx + c * velocity_.vy) * dt_, dyaw};
  const Pose2 from = true_pose_;
  Pose2 to = Compose(from, delta);
  const SweepResult sweep = collision_->Sweep(from, to);
  if (sweep.hit) {
    const double length = std::hypot(delta.x, delta.y);
    const double back = length > 0.0 ? kContactSkin_m / length : 1.0;
    to = Interpolate(from, to, std::max(0.0, sweep.fraction - back));
    // The contact point in base_link tells which bumper touched.
    const Pose2 contact = Between(to, Pose2{sweep.point_x, sweep.point_y, 0.0});
    (contact.x >= 0.0 ? bumper_.front : bumper_.rear) = true;
    if (!was_touching) ++collision_count_;
    velocity_ = Twist2{};
  }
  true_pose_ = to;

  // Odometry integrates the executed motion with drift proportional to it.
  const Pose2 moved = Between(from, to);
  const double dist = std::hypot(moved.x, moved.y);
  travelled_m_ += dist;
  rotated_rad_ += std::abs(moved.yaw);
  const OdometryNoiseOptions& n = options_.odometry;
  std::normal_distribution<double> unit(0.0, 1.0);
  const double trans_sd = n.trans_stddev_per_m * dist;
  const double rot_sd = n.rot_stddev_per_rad * std::abs(moved.yaw) + n.rot_stddev_per_m * dist;
  const Pose2 measured{moved.x + trans_sd * unit(rng_), moved.y + trans_sd * unit(rng_),
                       moved.yaw + rot_sd * unit(rng_)};
  odom_pose_ = Compose(odom_pose_, measured);
}

bool Simulator::Step() {
  ++tick_;
  IntegrateMotion();
  if ((tick_ - reset_tick_) % steps_per_scan_ != 0) return false;
  TakeScan(&scan_);
  return true;
}

int Simulator::StepToNextScan() {
  int steps = 1;
  while (!Step()) ++steps;
  return steps;
}

void Simulator::TakeScan(LaserScan* scan) {
  const LidarOptions& l = options_.robot.lidar;
  const Pose2 laser = Compose(true_pose_, Pose2{l.mount_x_m, l.mount_y_m, l.mount_yaw_rad});
  scan->stamp_s = time_s();
  scan->angle_min_rad = l.angle_min();
  scan->angle_increment_rad = l.angle_increment();
  scan->range_min_m = l.min_range_m;
  scan->range_max_m = l.max_range_m;
  scan->ranges_m.resize(static_cast<size_t>(std::max(0, l.num_beams)));
  caster_->CastFan(laser.x, laser.y, laser.yaw, scan->angle_min_rad, scan->angle_increment_rad,
                   l.num_beams, l.max_range_m, scan->ranges_m.data());
  std::normal_distribution<float> noise(0.0f, static_cast<float>(l.range_noise_stddev_m));
  const bool noisy = l.range_noise_stddev_m > 0.0;
  for (float& r : scan->ranges_m) {
    if (!std::isfinite(r)) continue;  // no return: stays +inf
    if (noisy) r += noise(rng_);
    if (r < l.min_range_m) {
      r = -std::numeric_limits<float>::infinity();
    } else if (r > l.max_range_m) {
      r = std::numeric_limits<float>::infinity();
    }
  }
}

}  // namespace explore::sim
