#include "explore/sim/box_ray_caster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace explore::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// 1/d for a zero direction component: large and finite, so 0 * inv never makes a NaN.
constexpr double kHugeInv = 1e30;

inline double SafeInv(double d) { return d == 0.0 ? kHugeInv : 1.0 / d; }

// Slab test: entry distance of the ray into box b, or +inf. Origins inside a box give 0.
inline double SlabEnter(const Box2& b, double ox, double oy, double ix, double iy) {
  double t0 = (b.min_x - ox) * ix, t1 = (b.max_x - ox) * ix;
  if (t0 > t1) std::swap(t0, t1);
  double u0 = (b.min_y - oy) * iy, u1 = (b.max_y - oy) * iy;
  if (u0 > u1) std::swap(u0, u1);
  const double enter = std::max(t0, u0), exit = std::min(t1, u1);
  if (enter > exit || exit < 0.0) return kInf;
  return std::max(enter, 0.0);
}

}  // namespace

BoxRayCaster::BoxRayCaster(std::vector<Box2> boxes, double bin_size_m)
    : boxes_(std::move(boxes)), bin_size_m_(bin_size_m) {
  if (!(bin_size_m_ > 0.0)) throw std::invalid_argument("bin_size_m must be positive");
  inv_bin_ = 1.0 / bin_size_m_;
  if (boxes_.empty()) return;
  double max_x = -kInf, max_y = -kInf;
  min_x_ = kInf;
  min_y_ = kInf;
  for (const Box2& b : boxes_) {
    min_x_ = std::min(min_x_, b.min_x);
    min_y_ = std::min(min_y_, b.min_y);
    max_x = std::max(max_x, b.max_x);
    max_y = std::max(max_y, b.max_y);
  }
  nx_ = std::max(1, static_cast<int>(std::ceil((max_x - min_x_) * inv_bin_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((max_y - min_y_) * inv_bin_)));
  auto bin_range = [&](const Box2& b, int* x0, int* x1, int* y0, int* y1) {
    *x0 = std::clamp(static_cast<int>(std::floor((b.min_x - min_x_) * inv_bin_)), 0, nx_ - 1);
    *x1 = std::clamp(static_cast<int>(std::floor((b.max_x - min_x_) * inv_bin_)), 0, nx_ - 1);
    *y0 = std::clamp(static_cast<int>(std::floor((b.min_y - min_y_) * inv_bin_)), 0, ny_ - 1);
    *y1 = std::clamp(static_cast<int>(std::floor((b.max_y - min_y_) * inv_bin_)), 0, ny_ - 1);
  };
  std::vector<uint32_t> count(static_cast<size_t>(nx_) * ny_ + 1, 0);
  for (const Box2& b : boxes_) {
    int x0, x1, y0, y1;
    bin_range(b, &x0, &x1, &y0, &y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) ++count[static_cast<size_t>(y) * nx_ + x + 1];
  }
  for (size_t i = 1; i < count.size(); ++i) count[i] += count[i - 1];
  bin_begin_ = count;
  items_.resize(count.back());
  for (uint32_t k = 0; k < boxes_.size(); ++k) {
    int x0, x1, y0, y1;
    bin_range(boxes_[k], &x0, &x1, &y0, &y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) items_[count[static_cast<size_t>(y) * nx_ + x]++] = k;
  }
}

double BoxRayCaster::Cast(double ox, double oy, double dx, double dy, double max_range_m) const {
  if (boxes_.empty()) return kInf;
  return CastInGrid(ox, oy, dx, dy, max_range_m);
}

double BoxRayCaster::CastInGrid(double ox, double oy, double dx, double dy,
                                double max_range_m) const {
  const double ix = SafeInv(dx), iy = SafeInv(dy);
  // Clip the ray to the grid's bounds.
  const Box2 grid{min_x_, min_y_, min_x_ + nx_ * bin_size_m_, min_y_ + ny_ * bin_size_m_};
  const double t_start = SlabEnter(grid, ox, oy, ix, iy);
  if (t_start > max_range_m) return kInf;
  const double sx = ox + dx * t_start, sy = oy + dy * t_start;
  int cx = std::clamp(static_cast<int>(std::floor((sx - min_x_) * inv_bin_)), 0, nx_ - 1);
  int cy = std::clamp(static_cast<int>(std::floor((sy - min_y_) * inv_bin_)), 0, ny_ - 1);
  const int step_x = dx > 0.0 ? 1 : -1, step_y = dy > 0.0 ? 1 : -1;
  // Distances along the ray to the next vertical and horizontal bin borders.
  double t_next_x = dx == 0.0 ? kInf : (min_x_ + (cx + (dx > 0.0)) * bin_size_m_ - ox) * ix;
  double t_next_y = dy == 0.0 ? kInf : (min_y_ + (cy + (dy > 0.0)) * bin_size_m_ - oy) * iy;
  const double t_delta_x = dx == 0.0 ? kInf : bin_size_m_ * std::abs(ix);
  const double t_delta_y = dy == 0.0 ? kInf : bin_size_m_ * std::abs(iy);
  double best = kInf;
  while (true) {
    const size_t bin = static_cast<size_t>(cy) * nx_ + cx;
    for (uint32_t k = bin_begin_[bin]; k < bin_begin_[bin + 1]; ++k) {
      best = std::min(best, SlabEnter(boxes_[items_[k]], ox, oy, ix, iy));
    }
    const double t_exit = std::min(t_next_x, t_next_y);
    // A hit no farther than this bin's exit cannot be beaten by boxes in later bins.
    if (best <= t_exit) break;
    if (t_exit > max_range_m) break;
    if (t_next_x < t_next_y) {
      cx += step_x;
      if (cx < 0 || cx >= nx_) break;
      t_next_x += t_delta_x;
    } else {
      cy += step_y;
      if (cy < 0 || cy >= ny_) break;
      t_next_y += t_delta_y;
    }
  }
  return best <= max_range_m ? best : kInf;
}

void BoxRayCaster::CastFan(double ox, double oy, double yaw, double angle_min,
                           double angle_increment, int n, double max_range_m, float* out) const {
  // Rotate the direction incrementally: one sincos for the fan instead of one per beam,
  // renormalised every beam so rounding does not accumulate.
  double c = std::cos(yaw + angle_min), s = std::sin(yaw + angle_min);
  const double ci = std::cos(angle_increment), si = std::sin(angle_increment);
  for (int i = 0; i < n; ++i) {
    out[i] = static_cast<float>(Cast(ox, oy, c, s, max_range_m));
    const double c2 = c * ci - s * si, s2 = s * ci + c * si;
    const double norm = 1.0 / std::sqrt(c2 * c2 + s2 * s2);
    c = c2 * norm;
    s = s2 * norm;
  }
}

double BoxRayCaster::DistanceToNearest(double x, double y, double max_distance_m) const {
  double best = max_distance_m;
  if (boxes_.empty()) return best;
  const int x0 = std::clamp(static_cast<int>(std::floor((x - best - min_x_) * inv_bin_)), 0, nx_ - 1);
  const int x1 = std::clamp(static_cast<int>(std::floor((x + best - min_x_) * inv_bin_)), 0, nx_ - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor((y - best - min_y_) * inv_bin_)), 0, ny_ - 1);
  const int y1 = std::clamp(static_cast<int>(std::floor((y + best - min_y_) * inv_bin_)), 0, ny_ - 1);
  for (int by = y0; by <= y1; ++by) {
    for (int bx = x0; bx <= x1; ++bx) {
      const size_t bin = static_cast<size_t>(by) * nx_ + bx;
      for (uint32_t k = bin_begin_[bin]; k < bin_begin_[bin + 1]; ++k) {
        const Box2& b = boxes_[items_[k]];
        const double ddx = std::max({b.min_x - x, 0.0, x - b.max_x});
        const double ddy = std::max({b.min_y - y, 0.0, y - b.max_y});
        best = std::min(best, std::hypot(ddx, ddy));
      }
    }
  }
  return best;
}

}  // namespace explore::sim
