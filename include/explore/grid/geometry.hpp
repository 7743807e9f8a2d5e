#pragma once
// Plain 2D geometry types shared by every subsystem (REP 103: metres, radians, x forward).

#include <cmath>

namespace explore {

/// A planar pose: position in metres, heading in radians (counter-clockwise from +x).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

/// A planar body twist: linear velocity in m/s along the body x and y axes, angular in rad/s.
struct Twist2 {
  double vx = 0.0;
  double vy = 0.0;
  double wz = 0.0;
};

/// An axis-aligned box in world coordinates, metres.
struct Box2 {
  double min_x = 0.0;
  double min_y = 0.0;
  double max_x = 0.0;
  double max_y = 0.0;
};

/// Wraps an angle in radians to [-pi, pi).
inline double NormalizeAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

/// Composes a ∘ b: b expressed in the frame of a.
inline Pose2 Compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, NormalizeAngle(a.yaw + b.yaw)};
}

/// The pose b expressed in the frame of a: a^-1 ∘ b.
inline Pose2 Between(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  const double dx = b.x - a.x, dy = b.y - a.y;
  return {c * dx + s * dy, -s * dx + c * dy, NormalizeAngle(b.yaw - a.yaw)};
}

}  // namespace explore
