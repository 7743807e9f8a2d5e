#pragma once
// Acceleration limits from three consecutive poses a, b, c and their steps dt1, dt2:
//   acc = (v(b, c, dt2) - v(a, b, dt1)) / ((dt1 + dt2) / 2),  velocities as in velocity_term.hpp
//   cost = w * [ pen(|acc_x| <= acc_lim_x)^2 + pen(|acc_y| <= acc_lim_y)^2
//              + pen(|acc_theta| <= acc_lim_theta)^2 ]
// The start variant uses the robot's measured velocity for v(a, b); the goal variant asks the
// band to end at rest (v = 0 after the last pose).

#include <cmath>

#include "explore/nav/teb/teb_options.hpp"
#include "explore/nav/teb/terms/penalties.hpp"

namespace explore::nav::teb {

namespace detail {
template <typename T>
void AccelerationResiduals(const TebOptions& o, double sqrt_w, const T* v1, const T* v2,
                           const T& dt, T* r) {
  const double e = o.penalty_epsilon;
  r[0] = T(sqrt_w) * PenaltyInterval((v2[0] - v1[0]) / dt, -o.acc_lim_x_mps2, o.acc_lim_x_mps2, e);
  r[1] = o.holonomic ? T(sqrt_w) * PenaltyInterval((v2[1] - v1[1]) / dt, -o.acc_lim_y_mps2,
                                                   o.acc_lim_y_mps2, e)
                     : T(0.0);
  r[2] = T(sqrt_w) * PenaltyInterval((v2[2] - v1[2]) / dt, -o.acc_lim_theta_radps2,
                                     o.acc_lim_theta_radps2, e);
}
}  // namespace detail

struct AccelerationTerm {
  explicit AccelerationTerm(const TebOptions& o) : o(o), sqrt_w(std::sqrt(o.weight_acceleration)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, const T* dt1, const T* dt2, T* r) const {
    T v1[3], v2[3];
    BodyVelocity(a, b, dt1[0], v1);
    BodyVelocity(b, c, dt2[0], v2);
    detail::AccelerationResiduals(o, sqrt_w, v1, v2, T(0.5) * (dt1[0] + dt2[0]), r);
    return true;
  }
  TebOptions o;
  double sqrt_w;
};

/// From the robot's measured body velocity (vx, vy, wz) into the first step.
struct AccelerationStartTerm {
  AccelerationStartTerm(const TebOptions& o, double vx, double vy, double wz)
      : o(o), sqrt_w(std::sqrt(o.weight_acceleration)), v0{vx, vy, wz} {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* dt, T* r) const {
    T v1[3];
    BodyVelocity(a, b, dt[0], v1);
    const T v0t[3] = {T(v0[0]), T(v0[1]), T(v0[2])};
    detail::AccelerationResiduals(o, sqrt_w, v0t, v1, dt[0], r);
    return true;
  }
  TebOptions o;
  double sqrt_w;
  double v0[3];
};

/// Out of the last step to rest at the goal.
struct AccelerationGoalTerm {
  explicit AccelerationGoalTerm(const TebOptions& o)
      : o(o), sqrt_w(std::sqrt(o.weight_acceleration)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* dt, T* r) const {
    T v[3];
    BodyVelocity(a, b, dt[0], v);
    const T zero[3] = {T(0.0), T(0.0), T(0.0)};
    detail::AccelerationResiduals(o, sqrt_w, v, zero, dt[0], r);
    return true;
  }
  TebOptions o;
  double sqrt_w;
};

}  // namespace explore::nav::teb
