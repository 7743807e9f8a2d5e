#pragma once
// Differential-drive kinematics between consecutive poses a and b (teb's non-holonomic edge):
// both headings must be tangent to one circular arc through the two positions,
//   r_nh = (cos yaw_a + cos yaw_b) * dy - (sin yaw_a + sin yaw_b) * dx,     cost = w_nh * r_nh^2
// and forward driving is preferred: r_fw = max(0, -(cos yaw_a * dx + sin yaw_a * dy)),
// cost = w_fw * r_fw^2. Only added when the robot is not holonomic.

#include <cmath>

namespace explore::nav::teb {

struct KinematicsTerm {
  KinematicsTerm(double w_nh, double w_forward)
      : sqrt_w_nh(std::sqrt(w_nh)), sqrt_w_forward(std::sqrt(w_forward)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    using std::cos;
    using std::sin;
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    r[0] = T(sqrt_w_nh) * ((cos(a[2]) + cos(b[2])) * dy - (sin(a[2]) + sin(b[2])) * dx);
    const T forward = cos(a[2]) * dx + sin(a[2]) * dy;
    r[1] = forward < T(0.0) ? T(-sqrt_w_forward) * forward : T(0.0);
    return true;
  }
  double sqrt_w_nh, sqrt_w_forward;
};

}  // namespace explore::nav::teb
