#pragma once
// A smoothed likelihood field of map points, the correlation grid of the scan matcher.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace explore::slam {

/// Cells hold round(255 * exp(-d^2 / (2 sigma^2))), d the distance in metres from the cell centre
/// to the nearest map point (cut off at 3 sigma): Karto's smeared correlation grid, with the
/// points placed at their exact positions so that interpolation between cells stays meaningful.
/// Row-major, row 0 at the lowest y.
class LikelihoodGrid {
 public:
  static constexpr int kMaxValue = 255;

  LikelihoodGrid() = default;

  /// Field of world_points_m over the box [min_m, max_m] (metres) at resolution_m, with the
  /// Gaussian smear smear_sigma_m (metres). Points outside the box still smear into it.
  static LikelihoodGrid Build(const std::vector<Eigen::Vector2f>& world_points_m,
                              const Eigen::Vector2d& min_m, const Eigen::Vector2d& max_m,
                              double resolution_m, double smear_sigma_m);

  /// A grid with cells factor times larger, each the maximum of the cells it covers, so that its
  /// response bounds the response of this grid anywhere inside a coarse cell.
  LikelihoodGrid MaxPooled(int factor) const;

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  /// World position of the outer corner of cell (0, 0), metres.
  const Eigen::Vector2d& origin_m() const { return origin_m_; }
  const std::vector<uint8_t>& cells() const { return cells_; }
  uint8_t at(int cx, int cy) const { return cells_[static_cast<size_t>(cy) * width_ + cx]; }
  bool empty() const { return cells_.empty(); }

  /// Mean cell value (nearest cell, in [0, 1]) of the world points; points outside count as 0.
  double Response(const std::vector<Eigen::Vector2f>& world_points_m) const;

 private:
  int width_ = 0;
  int height_ = 0;
  double resolution_m_ = 0.0;
  Eigen::Vector2d origin_m_ = Eigen::Vector2d::Zero();
  std::vector<uint8_t> cells_;
};

}  // namespace explore::slam
