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

// out[i] = max(in[i + lo], ..., in[i + lo + factor - 1]) over the indices in [0, n): the sliding
// window of one row, as element-wise maxima of shifted copies (which vectorise).
void SlidingMax(const uint8_t* in, int n, int factor, int lo, uint8_t* out) {
  std::fill(out, out + n, uint8_t{0});
  for (int k = lo; k < lo + factor; ++k) {
    const int a = std::max(0, -k), b = std::min(n, n - k);
    for (int i = a; i < b; ++i) out[i] = std::max(out[i], in[i + k]);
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
    if (cx + k < 0 || cy + k < 0 || cx - k >= g.width_ || cy - k >= g.height_) continue;
    // The Gaussian is separable, and along each axis the cells' weights follow a recurrence, so
    // a point costs four exponentials instead of (2k+1)^2.
    GaussianRow((cx - k + 0.5 - fx) * resolution_m, resolution_m, inv_two_var, step, &ex);
    GaussianRow((cy - k + 0.5 - fy) * resolution_m, resolution_m, inv_two_var, step, &ey);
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

CoarseGrid CoarseGrid::Build(const LikelihoodGrid& fine, int factor) {
  CoarseGrid g;
  g.factor_ = std::max(1, factor);
  const int f = g.factor_, w = fine.width(), h = fine.height();
  g.sub_width_ = (w + f - 1) / f;
  g.sub_height_ = (h + f - 1) / f;
  const size_t sub_size = static_cast<size_t>(g.sub_width_) * g.sub_height_;
  g.cells_.assign(sub_size * f * f, 0);
  if (w == 0 || h == 0) return g;
  const int lo = -(f / 2);
  // Separable: the maximum over rows, then over columns of that.
  std::vector<uint8_t> rows(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    SlidingMax(fine.cells().data() + static_cast<size_t>(y) * w, w, f, lo,
               rows.data() + static_cast<size_t>(y) * w);
  }
  // Columns: row y takes the element-wise maximum of rows [y + lo, y + lo + f), then its
  // cells go to the sub-grids of their x phase.
  std::vector<uint8_t> row(w);
  for (int y = 0; y < h; ++y) {
    const int a = std::max(0, y + lo), b = std::min(h, y + lo + f);
    std::fill(row.begin(), row.end(), uint8_t{0});
    for (int k = a; k < b; ++k) {
      const uint8_t* src = rows.data() + static_cast<size_t>(k) * w;
      for (int x = 0; x < w; ++x) row[x] = std::max(row[x], src[x]);
    }
    for (int px = 0; px < f; ++px) {
      uint8_t* dst = g.cells_.data() + static_cast<size_t>((y % f) * f + px) * sub_size +
                     static_cast<size_t>(y / f) * g.sub_width_;
      for (int bx = 0, x = px; x < w; ++bx, x += f) dst[bx] = row[x];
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
