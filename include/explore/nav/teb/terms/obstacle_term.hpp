#pragma once
// Obstacle clearance of one footprint circle: with d the distance from the circle's surface to
// the nearest obstacle (distance field at the circle centre minus half a cell minus the radius),
//   cost = w_obs * max(0, min_obstacle_dist + eps - d)^2     (the planner uses eps = 0: with
//          teb's 0.1 the thesis robot, 0.18 m wide, would not fit its 0.65 m doors)
//        + w_infl * max(0, min_obstacle_dist + inflation_dist - d)^2.
// The circle centre is p + R(yaw) (offset, 0). The distance field is bicubic-interpolated, so the
// term has smooth gradients even on a grid.

#include <ceres/cubic_interpolation.h>

#include <cmath>

#include "explore/nav/teb/terms/penalties.hpp"

namespace explore::nav::teb {

/// A distance field (metres, row-major, row = y) with its world placement.
struct DistanceField {
  using Grid = ceres::Grid2D<float, 1>;
  DistanceField(const float* data, int width, int height, double resolution_m, double origin_x_m,
                double origin_y_m)
      : grid(data, 0, height, 0, width),
        interpolator(grid),
        resolution_m(resolution_m),
        origin_x_m(origin_x_m),
        origin_y_m(origin_y_m) {}
  /// Distance in metres at world point (x, y) from the nearest obstacle cell centre.
  template <typename T>
  T At(const T& x, const T& y) const {
    // Cell centres sit at integer grid coordinates.
    const T col = (x - T(origin_x_m)) / T(resolution_m) - T(0.5);
    const T row = (y - T(origin_y_m)) / T(resolution_m) - T(0.5);
    T d;
    interpolator.Evaluate(row, col, &d);
    return d;
  }
  Grid grid;
  ceres::BiCubicInterpolator<Grid> interpolator;
  double resolution_m, origin_x_m, origin_y_m;
};

struct ObstacleTerm {
  ObstacleTerm(const DistanceField* field, double offset_m, double radius_m, double min_dist_m,
               double inflation_dist_m, double w_obstacle, double w_inflation, double eps)
      : field(field),
        offset_m(offset_m),
        radius_m(radius_m),
        min_dist_m(min_dist_m),
        inflation_dist_m(inflation_dist_m),
        sqrt_w_obstacle(std::sqrt(w_obstacle)),
        sqrt_w_inflation(std::sqrt(w_inflation)),
        eps(eps) {}

  /// Clearance in metres of the circle at this pose (negative: overlapping an obstacle).
  template <typename T>
  T Clearance(const T* pose) const {
    using std::cos;
    using std::sin;
    const T cx = pose[0] + T(offset_m) * cos(pose[2]);
    const T cy = pose[1] + T(offset_m) * sin(pose[2]);
    return field->At(cx, cy) - T(0.5 * field->resolution_m + radius_m);
  }

  template <typename T>
  bool operator()(const T* pose, T* r) const {
    const T d = Clearance(pose);
    r[0] = T(sqrt_w_obstacle) * PenaltyBelow(d, min_dist_m, eps);
    r[1] = T(sqrt_w_inflation) * PenaltyBelow(d, min_dist_m + inflation_dist_m, 0.0);
    return true;
  }

  const DistanceField* field;
  double offset_m, radius_m, min_dist_m, inflation_dist_m;
  double sqrt_w_obstacle, sqrt_w_inflation, eps;
};

/// The same clearance cost at the midpoint of the step between two band poses (position and
/// heading halfway), so the band cannot cut a thin wall's end between its samples:
///   p_mid = (p_a + p_b) / 2,  yaw_mid = yaw_a + wrap(yaw_b - yaw_a) / 2.
struct ObstacleMidpointTerm {
  explicit ObstacleMidpointTerm(const ObstacleTerm& at_pose) : term(at_pose) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T mid[3] = {T(0.5) * (a[0] + b[0]), T(0.5) * (a[1] + b[1]),
                      a[2] + T(0.5) * WrapAngle(b[2] - a[2])};
    return term(mid, r);
  }
  ObstacleTerm term;
};

}  // namespace explore::nav::teb
