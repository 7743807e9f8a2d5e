#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <ceres/ceres.h>

#include "explore/slam/likelihood_grid.hpp"

namespace explore::slam {

/// Bicubic (Catmull-Rom) interpolation of a row-major grid of bytes, samples at integer (row, col),
/// indices clamped to the grid: ceres::BiCubicInterpolator over ceres::Grid2D<uint8_t, 1>, with the
/// same formulas in the same order of operations (so the same values to the bit), minus its
/// per-sample bounds checks inside the grid. The scan refinement's hot loop.
class BicubicGrid {
 public:
  /// cells (width x height, row-major) must outlive the interpolator.
  BicubicGrid(const uint8_t* cells, int width, int height)
      : cells_(cells), width_(width), height_(height) {}

  /// Value f at (r, c) and its partial derivatives along rows (dfdr) and columns (dfdc); the
  /// derivative pointers may be null.
  void Evaluate(double r, double c, double* f, double* dfdr, double* dfdc) const {
    const int row = static_cast<int>(std::floor(r));
    const int col = static_cast<int>(std::floor(c));
    const double x = c - col;
    double fr[4], dr[4];
    if (row >= 1 && col >= 1 && row + 2 < height_ && col + 2 < width_) {
      const uint8_t* p = cells_ + static_cast<ptrdiff_t>(row - 1) * width_ + (col - 1);
      for (int k = 0; k < 4; ++k, p += width_) Spline(p[0], p[1], p[2], p[3], x, &fr[k], &dr[k]);
    } else {
      for (int k = 0; k < 4; ++k) {
        Spline(At(row - 1 + k, col - 1), At(row - 1 + k, col), At(row - 1 + k, col + 1),
               At(row - 1 + k, col + 2), x, &fr[k], &dr[k]);
      }
    }
    Spline(fr[0], fr[1], fr[2], fr[3], r - row, f, dfdr);
    if (dfdc != nullptr) Spline(dr[0], dr[1], dr[2], dr[3], r - row, dfdc, nullptr);
  }

 private:
  // ceres::CubicHermiteSpline: the Catmull-Rom segment between p1 and p2 at x in [0, 1).
  static void Spline(double p0, double p1, double p2, double p3, double x, double* f,
                     double* dfdx) {
    const double a = 0.5 * (-p0 + 3.0 * p1 - 3.0 * p2 + p3);
    const double b = 0.5 * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3);
    const double c = 0.5 * (-p0 + p2);
    const double d = p1;
    if (f != nullptr) *f = d + x * (c + x * (b + x * a));
    if (dfdx != nullptr) *dfdx = c + x * (2.0 * b + 3.0 * a * x);
  }

  double At(int r, int c) const {
    r = std::min(std::max(0, r), height_ - 1);
    c = std::min(std::max(0, c), width_ - 1);
    return cells_[static_cast<ptrdiff_t>(r) * width_ + c];
  }

  const uint8_t* cells_;
  int width_;
  int height_;
};

/// The scan refinement's cost on one pose block (x_m, y_m, yaw_rad): a residual per point,
///   r_i = w (1 - v(R(yaw) p_i + t) / kMaxValue),
/// v the bicubic interpolation of the likelihood grid (sample (row, col) at the cell centre),
/// with the Jacobian by the chain rule through the interpolator's own gradient,
///   dr_i/dt = -w / kMaxValue * grad v,  dr_i/dyaw = dr_i/dt . (dR/dyaw p_i),
/// the values automatic differentiation gives, without Jets through the spline.
class FieldCost : public ceres::CostFunction {
 public:
  using Interpolator = BicubicGrid;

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
