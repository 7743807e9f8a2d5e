#include "explore/slam/likelihood_grid.hpp"

#include <algorithm>
#include <cmath>

#include "explore/slam/scan.hpp"

namespace explore::slam {

LikelihoodGrid LikelihoodGrid::Build(const std::vector<Eigen::Vector2f>& world_points_m,
                                     const Eigen::Vector2d& min_m, const Eigen::Vector2d& max_m,
                                     double resolution_m, double smear_sigma_m) {
  LikelihoodGrid g;
  g.resolution_m_ = resolution_m;
  g.origin_m_ = min_m;
  g.width_ = std::max(0, static_cast<int>(std::ceil((max_m.x() - min_m.x()) / resolution_m)));
  g.height_ = std::max(0, static_cast<int>(std::ceil((max_m.y() - min_m.y()) / resolution_m)));
  g.cells_.assign(static_cast<size_t>(g.width_) * g.height_, 0);
  if (g.cells_.empty()) return g;

  // Many keyframes see the same walls: one mean point per cell bounds the work by the map area.
  const std::vector<Eigen::Vector2f> points = VoxelFilter(world_points_m, resolution_m);
  const int k = std::max(1, static_cast<int>(std::ceil(3.0 * smear_sigma_m / resolution_m)));
  const double inv_two_var = 1.0 / (2.0 * smear_sigma_m * smear_sigma_m);
  std::vector<double> ex(2 * k + 1), ey(2 * k + 1);
  for (const Eigen::Vector2f& p : points) {
    const double fx = (p.x() - min_m.x()) / resolution_m;
    const double fy = (p.y() - min_m.y()) / resolution_m;
    const int cx = static_cast<int>(std::floor(fx)), cy = static_cast<int>(std::floor(fy));
    if (cx + k < 0 || cy + k < 0 || cx - k >= g.width_ || cy - k >= g.height_) continue;
    // The Gaussian is separable: 2(2k+1) exponentials per point instead of (2k+1)^2.
    for (int d = -k; d <= k; ++d) {
      const double dx = (cx + d + 0.5 - fx) * resolution_m;
      const double dy = (cy + d + 0.5 - fy) * resolution_m;
      ex[d + k] = std::exp(-dx * dx * inv_two_var);
      ey[d + k] = std::exp(-dy * dy * inv_two_var);
    }
    const int x0 = std::max(0, cx - k), x1 = std::min(g.width_ - 1, cx + k);
    const int y0 = std::max(0, cy - k), y1 = std::min(g.height_ - 1, cy + k);
    for (int y = y0; y <= y1; ++y) {
      uint8_t* row = g.cells_.data() + static_cast<size_t>(y) * g.width_;
      const double wy = ey[y - cy + k] * kMaxValue;
      for (int x = x0; x <= x1; ++x) {
        const auto v = static_cast<uint8_t>(wy * ex[x - cx + k] + 0.5);
        row[x] = std::max(row[x], v);
      }
    }
  }
  return g;
}

LikelihoodGrid LikelihoodGrid::MaxPooled(int factor) const {
  LikelihoodGrid g;
  g.resolution_m_ = resolution_m_ * factor;
  g.origin_m_ = origin_m_;
  g.width_ = (width_ + factor - 1) / factor;
  g.height_ = (height_ + factor - 1) / factor;
  g.cells_.assign(static_cast<size_t>(g.width_) * g.height_, 0);
  // Rows first (whole rows, which vectorise), then the columns of the pooled row, so no index
  // is divided per source cell: local maps have about a million cells.
  std::vector<uint8_t> pooled_rows(width_);
  for (int yc = 0; yc < g.height_; ++yc) {
    const int y0 = yc * factor, y1 = std::min(height_, y0 + factor);
    std::copy_n(cells_.data() + static_cast<size_t>(y0) * width_, width_, pooled_rows.data());
    for (int y = y0 + 1; y < y1; ++y) {
      const uint8_t* src = cells_.data() + static_cast<size_t>(y) * width_;
      for (int x = 0; x < width_; ++x) pooled_rows[x] = std::max(pooled_rows[x], src[x]);
    }
    uint8_t* dst = g.cells_.data() + static_cast<size_t>(yc) * g.width_;
    for (int xc = 0, x = 0; xc < g.width_; ++xc) {
      uint8_t m = 0;
      for (const int end = std::min(width_, x + factor); x < end; ++x) m = std::max(m, pooled_rows[x]);
      dst[xc] = m;
    }
  }
  return g;
}

double LikelihoodGrid::Response(const std::vector<Eigen::Vector2f>& world_points_m) const {
  if (world_points_m.empty() || cells_.empty()) return 0.0;
  long sum = 0;
  for (const Eigen::Vector2f& p : world_points_m) {
    const int cx = static_cast<int>(std::floor((p.x() - origin_m_.x()) / resolution_m_));
    const int cy = static_cast<int>(std::floor((p.y() - origin_m_.y()) / resolution_m_));
    if (cx >= 0 && cy >= 0 && cx < width_ && cy < height_) sum += at(cx, cy);
  }
  return static_cast<double>(sum) / (kMaxValue * static_cast<double>(world_points_m.size()));
}

}  // namespace explore::slam
