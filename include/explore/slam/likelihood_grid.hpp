#pragma once
// A smoothed likelihood field of map points, the correlation grid of the scan matcher.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace explore::slam {

/// A box of grid cells [x0, x1) x [y0, y1); empty when x0 >= x1 or y0 >= y1.
struct CellBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x0 >= x1 || y0 >= y1; }
};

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

  /// Adds the smear of more points (each cell keeps the larger value, as Build does for all
  /// points at once; each call thins its own points to one per cell). Returns the cells that
  /// may have changed.
  CellBox Add(const std::vector<Eigen::Vector2f>& world_points_m, double smear_sigma_m);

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

/// The coarse level of the correlative search (the precomputation grid of Olson's
/// multi-resolution matcher and Cartographer's branch and bound): at the fine grid's resolution,
/// cell (x, y) holds the maximum of the f x f fine cells [x - f/2, x - f/2 + f) x
/// [y - f/2, y - f/2 + f). A scan's score on it at a translation therefore bounds its fine score at
/// each of the f x f fine translations around that one, so a coarse search in steps of f cells
/// followed by a fine search of f x f cells per candidate sees every translation.
/// Stored as f^2 sub-grids, one per phase (x mod f, y mod f), each f times coarser, so that the
/// translations in steps of f cells of one scan point read consecutive cells.
class CoarseGrid {
 public:
  CoarseGrid() = default;
  /// factor >= 1; cells outside the fine grid count as 0.
  static CoarseGrid Build(const LikelihoodGrid& fine, int factor);
  /// Recomputes the cells that depend on the fine cells in changed (fine has the geometry this
  /// grid was built with).
  void Update(const LikelihoodGrid& fine, const CellBox& changed);

  int factor() const { return factor_; }
  /// Size of each phase's sub-grid: ceil(fine size / factor).
  int sub_width() const { return sub_width_; }
  int sub_height() const { return sub_height_; }
  /// The sub-grid of phase (px, py), row-major: its cell (bx, by) is the coarse value of fine
  /// cell (bx f + px, by f + py).
  const uint8_t* phase(int px, int py) const {
    return cells_.data() + static_cast<size_t>(py * factor_ + px) * sub_width_ * sub_height_;
  }
  /// The coarse value of fine cell (x, y) (inside the fine grid).
  uint8_t at(int x, int y) const {
    return phase(x % factor_, y % factor_)[static_cast<size_t>(y / factor_) * sub_width_ +
                                          x / factor_];
  }

 private:
  int factor_ = 1;
  int sub_width_ = 0;
  int sub_height_ = 0;
  std::vector<uint8_t> cells_;
};

}  // namespace explore::slam
