#include "explore/slam/likelihood_grid.hpp"

#include <algorithm>
#include <cmath>

#include "explore/slam/scan.hpp"

namespace explore::slam {
namespace {

// w[i] = exp(-(u0 + i r)^2 a) for i in [0, w.size()), by the recurrence w[i + 1] = w[i] q[i],
// q[i] = exp(-(2 u0 r + (2 i + 1) r^2) a), q[i + 1] = q[i] c, c = exp(-2 r^2 a).
void GaussianRow(double u0, double r, double a, double c, std::vector<double>* w) {
  double g = std::exp(-u0 * u0 * a);
  double q = std::exp(-(2.0 * u0 * r + r * r) * a);
  for (double& v : *w) {
    v = g;
    g *= q;
    q *= c;
  }
}

}  // namespace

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

  g.Add(world_points_m, smear_sigma_m);
  return g;
}

CellBox LikelihoodGrid::Add(const std::vector<Eigen::Vector2f>& world_points_m,
                            double smear_sigma_m) {
  CellBox box{width_, height_, 0, 0};
  if (cells_.empty()) return box;
  const double resolution_m = resolution_m_;
  const Eigen::Vector2d& min_m = origin_m_;
  // Many keyframes see the same walls: one mean point per cell bounds the work by the map area.
  const std::vector<Eigen::Vector2f> points = VoxelFilter(world_points_m, resolution_m);
  const int k = std::max(1, static_cast<int>(std::ceil(3.0 * smear_sigma_m / resolution_m)));
  const double inv_two_var = 1.0 / (2.0 * smear_sigma_m * smear_sigma_m);
  std::vector<double> ex(2 * k + 1), ey(2 * k + 1);
  const double step = std::exp(-2.0 * resolution_m * resolution_m * inv_two_var);
  for (const Eigen::Vector2f& p : points) {
    const double fx = (p.x() - min_m.x()) / resolution_m;
    const double fy = (p.y() - min_m.y()) / resolution_m;
    const int cx = static_cast<int>(std::floor(fx)), cy = static_cast<int>(std::floor(fy));
    if (cx + k < 0 || cy + k < 0 || cx - k >= width_ || cy - k >= height_) continue;
    // The Gaussian is separable, and along each axis the cells' weights follow a recurrence, so
    // a point costs four exponentials instead of (2k+1)^2.
    GaussianRow((cx - k + 0.5 - fx) * resolution_m, resolution_m, inv_two_var, step, &ex);
    GaussianRow((cy - k + 0.5 - fy) * resolution_m, resolution_m, inv_two_var, step, &ey);
    const int x0 = std::max(0, cx - k), x1 = std::min(width_ - 1, cx + k);
    const int y0 = std::max(0, cy - k), y1 = std::min(height_ - 1, cy + k);
    box = {std::min(box.x0, x0), std::min(box.y0, y0), std::max(box.x1, x1 + 1),
           std::max(box.y1, y1 + 1)};
    for (int y = y0; y <= y1; ++y) {
      uint8_t* row = cells_.data() + static_cast<size_t>(y) * width_;
      const double wy = ey[y - cy + k] * kMaxValue;
      for (int x = x0; x <= x1; ++x) {
        const auto v = static_cast<uint8_t>(wy * ex[x - cx + k] + 0.5);
        row[x] = std::max(row[x], v);
      }
    }
  }
  return box;
}

CoarseGrid CoarseGrid::Build(const LikelihoodGrid& fine, int factor) {
  CoarseGrid g;
  g.factor_ = std::max(1, factor);
  const int f = g.factor_, w = fine.width(), h = fine.height();
  g.sub_width_ = (w + f - 1) / f;
  g.sub_height_ = (h + f - 1) / f;
  const size_t sub_size = static_cast<size_t>(g.sub_width_) * g.sub_height_;
  g.cells_.assign(sub_size * f * f, 0);
  if (w == 0 || h == 0) return g;
  g.Update(fine, CellBox{0, 0, w, h});
  return g;
}

void CoarseGrid::Update(const LikelihoodGrid& fine, const CellBox& changed) {
  const int f = factor_, w = fine.width(), h = fine.height();
  const int lo = -(f / 2);
  // Coarse cell x covers fine cells [x + lo, x + lo + f): those covering a changed cell.
  const int x0 = std::max(0, changed.x0 - lo - f + 1), x1 = std::min(w, changed.x1 - lo);
  const int y0 = std::max(0, changed.y0 - lo - f + 1), y1 = std::min(h, changed.y1 - lo);
  if (x0 >= x1 || y0 >= y1) return;
  const size_t sub_size = static_cast<size_t>(sub_width_) * sub_height_;
  const int n = x1 - x0;
  // Separable: the maximum over rows, then over columns of that. rows holds, for fine rows
  // [y0 + lo, y1 + lo + f - 1), the row maxima of the columns [x0, x1).
  const int ry0 = std::max(0, y0 + lo), ry1 = std::min(h, y1 + lo + f - 1);
  std::vector<uint8_t> rows(static_cast<size_t>(n) * std::max(0, ry1 - ry0));
  for (int y = ry0; y < ry1; ++y) {
    const uint8_t* src = fine.cells().data() + static_cast<size_t>(y) * w;
    uint8_t* dst = rows.data() + static_cast<size_t>(y - ry0) * n;
    std::fill(dst, dst + n, uint8_t{0});
    for (int k = lo; k < lo + f; ++k) {
      const int a = std::max(x0, -k), b = std::min(x1, w - k);
      for (int x = a; x < b; ++x) dst[x - x0] = std::max(dst[x - x0], src[x + k]);
    }
  }
  // Columns: row y takes the element-wise maximum of rows [y + lo, y + lo + f), then its
  // cells go to the sub-grids of their x phase.
  std::vector<uint8_t> row(n);
  for (int y = y0; y < y1; ++y) {
    const int a = std::max(ry0, y + lo), b = std::min(ry1, y + lo + f);
    std::fill(row.begin(), row.end(), uint8_t{0});
    for (int k = a; k < b; ++k) {
      const uint8_t* src = rows.data() + static_cast<size_t>(k - ry0) * n;
      for (int i = 0; i < n; ++i) row[i] = std::max(row[i], src[i]);
    }
    for (int px = 0; px < f; ++px) {
      uint8_t* dst = cells_.data() + static_cast<size_t>((y % f) * f + px) * sub_size +
                     static_cast<size_t>(y / f) * sub_width_;
      const int first = x0 + ((px - x0 % f) % f + f) % f;  // the first x >= x0 of phase px
      for (int x = first, bx = first / f; x < x1; x += f, ++bx) dst[bx] = row[x - x0];
    }
  }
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
