#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include "explore/slam/likelihood_grid.hpp"

namespace explore::slam {

/// The scan refinement's cost on one pose block (x_m, y_m, yaw_rad): a residual per point,
///   r_i = w (1 - v(R(yaw) p_i + t) / kMaxValue),
/// v the bicubic interpolation of the likelihood grid (sample (row, col) at the cell centre),
/// with the Jacobian by the chain rule through the interpolator's own gradient,
///   dr_i/dt = -w / kMaxValue * grad v,  dr_i/dyaw = dr_i/dt . (dR/dyaw p_i),
/// the values automatic differentiation gives, without Jets through the spline.
class FieldCost : public ceres::CostFunction {
 public:
  using Interpolator = ceres::BiCubicInterpolator<ceres::Grid2D<uint8_t, 1>>;

  /// points (robot frame, metres) and interpolator must outlive the cost; inv_resolution in
  /// cells per metre, origin_* the grid's lower corner in metres.
  FieldCost(const Interpolator* interpolator, const std::vector<Eigen::Vector2f>* points,
            double origin_x, double origin_y, double inv_resolution, double weight)
      : interpolator_(interpolator),
        points_(points),
        origin_x_(origin_x),
        origin_y_(origin_y),
        inv_resolution_(inv_resolution),
        weight_(weight) {
    set_num_residuals(static_cast<int>(points->size()));
    mutable_parameter_block_sizes()->push_back(3);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* pose = parameters[0];
    const double c = std::cos(pose[2]), s = std::sin(pose[2]);
    const double scale = weight_ / LikelihoodGrid::kMaxValue;
    double* jac = jacobians != nullptr ? jacobians[0] : nullptr;
    for (size_t i = 0; i < points_->size(); ++i) {
      const Eigen::Vector2f& p = (*points_)[i];
      const double x = c * p.x() - s * p.y() + pose[0];
      const double y = s * p.x() + c * p.y() + pose[1];
      // Sample (row, col) sits at the cell centre.
      const double col = (x - origin_x_) * inv_resolution_ - 0.5;
      const double row = (y - origin_y_) * inv_resolution_ - 0.5;
      double v, dv_drow, dv_dcol;
      interpolator_->Evaluate(row, col, &v, &dv_drow, &dv_dcol);
      residuals[i] = weight_ - scale * v;
      if (jac == nullptr) continue;
      const double dr_dx = -scale * dv_dcol * inv_resolution_;
      const double dr_dy = -scale * dv_drow * inv_resolution_;
      double* row_i = jac + 3 * i;
      row_i[0] = dr_dx;
      row_i[1] = dr_dy;
      row_i[2] = dr_dx * (-s * p.x() - c * p.y()) + dr_dy * (c * p.x() - s * p.y());
    }
    return true;
  }

 private:
  const Interpolator* interpolator_;
  const std::vector<Eigen::Vector2f>* points_;
  double origin_x_, origin_y_, inv_resolution_, weight_;
};

}  // namespace explore::slam
