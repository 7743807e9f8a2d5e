#pragma once
// Path following: cost = w * |p - proj_AB(p)|^2, the squared distance of a band pose's position
// p to its nearest segment AB of the global path (the segment is chosen when the problem is
// built; within the segment the projection parameter t = clamp((p-A).(B-A) / |B-A|^2, 0, 1)).

#include <Eigen/Core>

#include <cmath>

namespace explore::nav::teb {

struct PathTerm {
  PathTerm(double weight, const Eigen::Vector2d& a, const Eigen::Vector2d& b)
      : sqrt_w(std::sqrt(weight)), a(a), b(b) {}
  /// Residuals: sqrt(w) * (p - proj), two components.
  template <typename T>
  bool operator()(const T* pose, T* r) const {
    const T abx = T(b.x() - a.x()), aby = T(b.y() - a.y());
    const T len2 = abx * abx + aby * aby;
    T t = T(0.0);
    if (len2 > T(1e-12)) {
      t = ((pose[0] - T(a.x())) * abx + (pose[1] - T(a.y())) * aby) / len2;
      if (t < T(0.0)) t = T(0.0);
      if (t > T(1.0)) t = T(1.0);
    }
    r[0] = T(sqrt_w) * (pose[0] - (T(a.x()) + t * abx));
    r[1] = T(sqrt_w) * (pose[1] - (T(a.y()) + t * aby));
    return true;
  }
  double sqrt_w;
  Eigen::Vector2d a, b;
};

}  // namespace explore::nav::teb
