#pragma once
// Velocity limits between consecutive poses a, b over dt, in a's robot frame:
//   v = (R(yaw_a)^T (p_b - p_a) / dt, wrap(yaw_b - yaw_a) / dt)
//   cost = w * [ pen(vx in [-max_back, max_x])^2 + pen(vy in [-max_y, max_y])^2
//              + pen(wz in [-max_w, max_w])^2 + pen(sqrt(vx^2 + vy^2) <= max_speed)^2 ]
// The last bound keeps a holonomic robot from driving diagonally at max_x and max_y combined.
// For a differential drive, vy is left to the kinematics term.

#include <cmath>

#include "explore/nav/teb/teb_options.hpp"
#include "explore/nav/teb/terms/penalties.hpp"

namespace explore::nav::teb {

struct VelocityTerm {
  VelocityTerm(const TebOptions& o) : o(o), sqrt_w(std::sqrt(o.weight_velocity)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* dt, T* r) const {
    using std::sqrt;
    T v[3];
    BodyVelocity(a, b, dt[0], v);
    const double e = o.penalty_epsilon;
    r[0] = T(sqrt_w) * PenaltyInterval(v[0], -o.max_vel_x_backwards_mps, o.max_vel_x_mps, e);
    r[1] = o.holonomic ? T(sqrt_w) * PenaltyInterval(v[1], -o.max_vel_y_mps, o.max_vel_y_mps, e)
                       : T(0.0);
    r[2] = T(sqrt_w) * PenaltyInterval(v[2], -o.max_vel_theta_radps, o.max_vel_theta_radps, e);
    r[3] = T(sqrt_w) * PenaltyAbove(sqrt(v[0] * v[0] + v[1] * v[1] + T(1e-12)), o.max_speed_mps, e);
    return true;
  }
  TebOptions o;
  double sqrt_w;
};

}  // namespace explore::nav::teb
