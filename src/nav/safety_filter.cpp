#include "explore/nav/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace explore::nav {
namespace {

// Moves value towards target by at most step.
double Toward(double value, double target, double step) {
  return value + std::clamp(target - value, -step, step);
}

}  // namespace

void Validate(const SafetyOptions& o) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0)) throw std::invalid_argument(std::string("safety: ") + name + " must be > 0");
  };
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0.0)) throw std::invalid_argument(std::string("safety: ") + name + " must be >= 0");
  };
  non_negative(o.max_vel_x_mps, "max_vel_x_mps");
  non_negative(o.max_vel_y_mps, "max_vel_y_mps");
  non_negative(o.max_speed_mps, "max_speed_mps");
  non_negative(o.max_vel_theta_radps, "max_vel_theta_radps");
  positive(o.acc_lim_x_mps2, "acc_lim_x_mps2");
  positive(o.acc_lim_y_mps2, "acc_lim_y_mps2");
  positive(o.acc_lim_theta_radps2, "acc_lim_theta_radps2");
  positive(o.estop_stop_distance_m, "estop_stop_distance_m");
  positive(o.base_decel_mps2, "base_decel_mps2");
  positive(o.period_s, "period_s");
  non_negative(o.stop_distance_m, "stop_distance_m");
  non_negative(o.corridor_margin_m, "corridor_margin_m");
  positive(o.hull_length_m, "hull_length_m");
  positive(o.hull_width_m, "hull_width_m");
  positive(o.scan_timeout_s, "scan_timeout_s");
  positive(o.odom_timeout_s, "odom_timeout_s");
  positive(o.tf_timeout_s, "tf_timeout_s");
  positive(o.cmd_timeout_s, "cmd_timeout_s");
  if (o.slowdown_distance_m <= o.stop_distance_m) {
    throw std::invalid_argument("safety: slowdown_distance_m must be > stop_distance_m");
  }
}

const char* ToString(SafetyState state) {
  switch (state) {
    case SafetyState::kOk: return "ok";
    case SafetyState::kSlowed: return "slowed";
    case SafetyState::kEstop: return "estop";
    case SafetyState::kStaleScan: return "stale_scan";
    case SafetyState::kStaleOdom: return "stale_odom";
    case SafetyState::kStaleTf: return "stale_tf";
    case SafetyState::kNoCommand: return "no_command";
  }
  return "unknown";
}

SafetyFilter::SafetyFilter(SafetyOptions options) : o_(options) {
  Validate(o_);
  // v T + v^2 / (2 a) = d  =>  v = a (sqrt(T^2 + 2 d / a) - T).
  const double a = o_.base_decel_mps2, t = o_.period_s;
  estop_cap_mps_ = a * (std::sqrt(t * t + 2.0 * o_.estop_stop_distance_m / a) - t);
}

void SafetyFilter::SetScan(std::vector<Eigen::Vector2d> points_base_m, double stamp_s) {
  scan_ = std::move(points_base_m);
  scan_s_ = stamp_s;
}

void SafetyFilter::SetCommand(const Twist2& cmd, double now_s) {
  cmd_ = cmd;
  cmd_s_ = now_s;
}

double SafetyFilter::Clearance(double ux, double uy) const {
  // The hull's half extents along the motion and across it.
  const double hx = o_.hull_length_m / 2, hy = o_.hull_width_m / 2;
  const double ahead_extent = std::abs(ux) * hx + std::abs(uy) * hy;
  const double half_width = std::abs(uy) * hx + std::abs(ux) * hy + o_.corridor_margin_m;
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& p : scan_) {
    const double ahead = p.x() * ux + p.y() * uy;
    const double lateral = std::abs(p.x() * uy - p.y() * ux);
    if (ahead > 0.0 && lateral < half_width) best = std::min(best, ahead - ahead_extent);
  }
  return best;
}

Twist2 SafetyFilter::Update(double now_s, double dt_s) {
  if (estop_) {
    state_ = SafetyState::kEstop;
  } else if (now_s - scan_s_ > o_.scan_timeout_s) {
    state_ = SafetyState::kStaleScan;
  } else if (now_s - odom_s_ > o_.odom_timeout_s) {
    state_ = SafetyState::kStaleOdom;
  } else if (now_s - tf_s_ > o_.tf_timeout_s) {
    state_ = SafetyState::kStaleTf;
  } else if (now_s - cmd_s_ > o_.cmd_timeout_s) {
    state_ = SafetyState::kNoCommand;
  } else {
    state_ = SafetyState::kOk;
  }
  if (state_ != SafetyState::kOk) {
    // Stopping is the base's job, at once: no deceleration ramp on a reason to stop.
    out_ = Twist2{};
    return out_;
  }
  Twist2 target{std::clamp(cmd_.vx, -o_.max_vel_x_mps, o_.max_vel_x_mps),
                std::clamp(cmd_.vy, -o_.max_vel_y_mps, o_.max_vel_y_mps),
                std::clamp(cmd_.wz, -o_.max_vel_theta_radps, o_.max_vel_theta_radps)};
  const double speed = std::hypot(target.vx, target.vy);
  if (speed > 1e-9) {
    // Slow down towards what the raw scan shows ahead: the allowed speed is linear in the free
    // distance, zero at stop_distance_m.
    const double free_m = Clearance(target.vx / speed, target.vy / speed);
    const double scale = std::clamp((free_m - o_.stop_distance_m) /
                                        (o_.slowdown_distance_m - o_.stop_distance_m),
                                    0.0, 1.0);
    const double allowed = std::min(o_.max_speed_mps, estop_cap_mps_) * scale;
    if (speed > allowed) {
      if (scale < 1.0) state_ = SafetyState::kSlowed;
      target.vx *= allowed / speed;
      target.vy *= allowed / speed;
    }
  }
  out_.vx = Toward(out_.vx, target.vx, o_.acc_lim_x_mps2 * dt_s);
  out_.vy = Toward(out_.vy, target.vy, o_.acc_lim_y_mps2 * dt_s);
  out_.wz = Toward(out_.wz, target.wz, o_.acc_lim_theta_radps2 * dt_s);
  return out_;
}

}  // namespace explore::nav
