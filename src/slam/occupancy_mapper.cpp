#include "explore/slam/occupancy_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace explore::slam {
namespace {

// Cells of the segment from (x0, y0) to (x1, y1), excluding the last one (Bresenham).
template <typename Visit>
void TraceRay(int x0, int y0, int x1, int y1, Visit&& visit) {
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  while (x0 != x1 || y0 != y1) {
    visit(x0, y0);
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

}  // namespace

grid::GridMap BuildOccupancyGrid(const std::vector<Pose2>& poses,
                                 const std::vector<const PointScan*>& scans, double resolution_m,
                                 const OccupancyMapperOptions& options) {
  return OccupancyMapper(options).Build(poses, scans, resolution_m);
}

void OccupancyMapper::Reset() {
  resolution_m_ = 0.0;  // the next Build starts over
  traced_.clear();
  w_ = h_ = 0;
  log_odds_.clear();
  seen_.clear();
  lo_x_ = lo_y_ = std::numeric_limits<double>::max();
  hi_x_ = hi_y_ = -std::numeric_limits<double>::max();
}

void OccupancyMapper::Cover(int x0, int y0, int x1, int y1) {
  if (w_ > 0 && x0 >= x0_ && y0 >= y0_ && x1 < x0_ + w_ && y1 < y0_ + h_) return;
  // Grow with a margin so that a map growing a little per keyframe is not copied every time.
  const int margin = 64;
  int nx0 = x0 - margin, ny0 = y0 - margin, nx1 = x1 + margin, ny1 = y1 + margin;
  if (w_ > 0) {
    nx0 = std::min(nx0, x0_);
    ny0 = std::min(ny0, y0_);
    nx1 = std::max(nx1, x0_ + w_ - 1);
    ny1 = std::max(ny1, y0_ + h_ - 1);
  }
  const int nw = nx1 - nx0 + 1, nh = ny1 - ny0 + 1;
  std::vector<float> log_odds(static_cast<size_t>(nw) * nh, 0.0f);
  std::vector<uint8_t> seen(log_odds.size(), 0);
  for (int y = 0; y < h_; ++y) {
    const size_t from = static_cast<size_t>(y) * w_;
    const size_t to = static_cast<size_t>(y + y0_ - ny0) * nw + (x0_ - nx0);
    std::copy_n(log_odds_.begin() + from, w_, log_odds.begin() + to);
    std::copy_n(seen_.begin() + from, w_, seen.begin() + to);
  }
  log_odds_ = std::move(log_odds);
  seen_ = std::move(seen);
  x0_ = nx0;
  y0_ = ny0;
  w_ = nw;
  h_ = nh;
}

void OccupancyMapper::Trace(const Pose2& pose, const PointScan& scan) {
  const double res = resolution_m_;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double ox = pose.x + c * scan.origin_m.x() - s * scan.origin_m.y();
  const double oy = pose.y + s * scan.origin_m.x() + c * scan.origin_m.y();
  auto lattice = [res](double v) { return static_cast<int>(std::floor(v / res)); };
  struct Beam {
    int x, y;
    bool hit;
  };
  std::vector<Beam> beams;
  beams.reserve(scan.points_m.size() + scan.misses_m.size());
  const int sx = lattice(ox), sy = lattice(oy);
  int x0 = sx, y0 = sy, x1 = sx, y1 = sy;
  auto add = [&](const Eigen::Vector2f& q, bool hit) {
    const double ex = pose.x + c * q.x() - s * q.y();
    const double ey = pose.y + s * q.x() + c * q.y();
    lo_x_ = std::min(lo_x_, ex);
    lo_y_ = std::min(lo_y_, ey);
    hi_x_ = std::max(hi_x_, ex);
    hi_y_ = std::max(hi_y_, ey);
    const Beam b{lattice(ex), lattice(ey), hit};
    x0 = std::min(x0, b.x);
    y0 = std::min(y0, b.y);
    x1 = std::max(x1, b.x);
    y1 = std::max(y1, b.y);
    beams.push_back(b);
  };
  for (const Eigen::Vector2f& q : scan.points_m) add(q, true);
  for (const Eigen::Vector2f& q : scan.misses_m) add(q, false);
  if (beams.empty()) return;
  lo_x_ = std::min(lo_x_, ox);
  lo_y_ = std::min(lo_y_, oy);
  hi_x_ = std::max(hi_x_, ox);
  hi_y_ = std::max(hi_y_, oy);
  Cover(x0, y0, x1, y1);
  const auto lo = static_cast<float>(options_.min_log_odds);
  const auto hi = static_cast<float>(options_.max_log_odds);
  const auto miss = static_cast<float>(options_.miss_log_odds);
  const auto hit = static_cast<float>(options_.hit_log_odds);
  // Clamped sums depend on the order of the updates: beams in scan order, scans in keyframe
  // order, whether traced now or in an earlier Build.
  auto update = [&](int x, int y, float delta) {
    const size_t i = static_cast<size_t>(y - y0_) * w_ + (x - x0_);
    log_odds_[i] = std::clamp(log_odds_[i] + delta, lo, hi);
    seen_[i] = 1;
  };
  for (const Beam& b : beams) {
    TraceRay(sx, sy, b.x, b.y, [&](int x, int y) { update(x, y, miss); });
    update(b.x, b.y, b.hit ? hit : miss);
  }
}

grid::GridMap OccupancyMapper::Build(const std::vector<Pose2>& poses,
                                     const std::vector<const PointScan*>& scans,
                                     double resolution_m) {
  const size_t n = std::min(poses.size(), scans.size());
  bool keep = resolution_m_ > 0.0 && resolution_m == resolution_m_ && traced_.size() <= n;
  for (size_t k = 0; keep && k < traced_.size(); ++k) {
    keep = poses[k].x == traced_[k].x && poses[k].y == traced_[k].y && poses[k].yaw == traced_[k].yaw;
  }
  if (!keep) {
    Reset();
    resolution_m_ = resolution_m;
    ++rebuilds_;
  }
  for (size_t k = traced_.size(); k < n; ++k) {
    Trace(poses[k], *scans[k]);
    traced_.push_back(poses[k]);
  }

  grid::GridMap map;
  map.resolution_m = resolution_m;
  if (w_ == 0) return map;
  const double pad = options_.padding_m;
  const int gx0 = static_cast<int>(std::floor((lo_x_ - pad) / resolution_m));
  const int gy0 = static_cast<int>(std::floor((lo_y_ - pad) / resolution_m));
  map.origin_x_m = gx0 * resolution_m;
  map.origin_y_m = gy0 * resolution_m;
  map.width = static_cast<int>(std::ceil((hi_x_ + pad - map.origin_x_m) / resolution_m));
  map.height = static_cast<int>(std::ceil((hi_y_ + pad - map.origin_y_m) / resolution_m));
  map.cells.assign(static_cast<size_t>(map.width) * map.height, grid::GridMap::kUnknown);
  for (int y = 0; y < map.height; ++y) {
    const int ky = y + gy0 - y0_;
    if (ky < 0 || ky >= h_) continue;  // the padding beyond every traced cell
    for (int x = 0; x < map.width; ++x) {
      const int kx = x + gx0 - x0_;
      if (kx < 0 || kx >= w_) continue;
      const size_t i = static_cast<size_t>(ky) * w_ + kx;
      if (!seen_[i]) continue;
      int8_t& cell = map.cells[static_cast<size_t>(y) * map.width + x];
      if (log_odds_[i] < options_.free_log_odds_threshold) {
        cell = grid::GridMap::kFree;
      } else {
        const double p = 1.0 / (1.0 + std::exp(-log_odds_[i]));
        cell = static_cast<int8_t>(std::clamp(static_cast<int>(std::lround(100.0 * p)), 1, 100));
      }
    }
  }
  return map;
}

}  // namespace explore::slam
