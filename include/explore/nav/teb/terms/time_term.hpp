#pragma once
// Time optimality: cost = w * dt^2 for each step, so the band wants the shortest total time.

#include <cmath>

namespace explore::nav::teb {

struct TimeTerm {
  explicit TimeTerm(double weight) : sqrt_w(std::sqrt(weight)) {}
  /// Residual r = sqrt(w) * dt.
  template <typename T>
  bool operator()(const T* dt, T* r) const {
    r[0] = T(sqrt_w) * dt[0];
    return true;
  }
  double sqrt_w;
};

}  // namespace explore::nav::teb
