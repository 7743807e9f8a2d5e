#pragma once
// Hinge penalties shared by the TEB cost terms (teb_local_planner's penalty functions):
// zero inside the allowed range shrunk by epsilon, linear outside it. Templated for Ceres Jets.

#include <ceres/jet.h>

#include <cmath>

namespace explore::nav::teb {

/// max(0, (lower + eps) - x): penalises x below lower.
template <typename T>
T PenaltyBelow(const T& x, double lower, double eps) {
  const T gap = T(lower + eps) - x;
  return gap > T(0.0) ? gap : T(0.0);
}

/// max(0, x - (upper - eps)): penalises x above upper.
template <typename T>
T PenaltyAbove(const T& x, double upper, double eps) {
  const T gap = x - T(upper - eps);
  return gap > T(0.0) ? gap : T(0.0);
}

/// Penalises x outside [lower, upper].
template <typename T>
T PenaltyInterval(const T& x, double lower, double upper, double eps) {
  return PenaltyBelow(x, lower, eps) + PenaltyAbove(x, upper, eps);
}

/// Wraps an angle to (-pi, pi] in a way Jets can differentiate.
template <typename T>
T WrapAngle(const T& a) {
  using std::atan2;
  using std::cos;
  using std::sin;
  return atan2(sin(a), cos(a));
}

/// Body-frame velocity (vx, vy, wz) of the motion from pose a to pose b ([x, y, yaw] arrays)
/// over dt seconds, expressed in the frame of a.
template <typename T>
void BodyVelocity(const T* a, const T* b, const T& dt, T* v) {
  using std::cos;
  using std::sin;
  const T c = cos(a[2]), s = sin(a[2]);
  const T dx = b[0] - a[0], dy = b[1] - a[1];
  v[0] = (c * dx + s * dy) / dt;
  v[1] = (-s * dx + c * dy) / dt;
  v[2] = WrapAngle(b[2] - a[2]) / dt;
}

}  // namespace explore::nav::teb
