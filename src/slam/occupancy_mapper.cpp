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
  grid::GridMap map;
  map.resolution_m = resolution_m;
  const size_t n = std::min(poses.size(), scans.size());
  // World-frame beams first: their extent sizes the grid.
  struct Ray {
    float ox, oy, ex, ey;
    bool hit;
  };
  std::vector<Ray> rays;
  double lo_x = std::numeric_limits<double>::max(), lo_y = lo_x;
  double hi_x = -lo_x, hi_y = -lo_x;
  for (size_t k = 0; k < n; ++k) {
    const Pose2& p = poses[k];
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    const PointScan& scan = *scans[k];
    const float ox = static_cast<float>(p.x + c * scan.origin_m.x() - s * scan.origin_m.y());
    const float oy = static_cast<float>(p.y + s * scan.origin_m.x() + c * scan.origin_m.y());
    auto add = [&](const Eigen::Vector2f& q, bool hit) {
      const float ex = static_cast<float>(p.x + c * q.x() - s * q.y());
      const float ey = static_cast<float>(p.y + s * q.x() + c * q.y());
      rays.push_back({ox, oy, ex, ey, hit});
      lo_x = std::min({lo_x, double(ex), double(ox)});
      lo_y = std::min({lo_y, double(ey), double(oy)});
      hi_x = std::max({hi_x, double(ex), double(ox)});
      hi_y = std::max({hi_y, double(ey), double(oy)});
    };
    for (const Eigen::Vector2f& q : scan.points_m) add(q, true);
    for (const Eigen::Vector2f& q : scan.misses_m) add(q, false);
  }
  if (rays.empty()) return map;
  map.origin_x_m = std::floor((lo_x - options.padding_m) / resolution_m) * resolution_m;
  map.origin_y_m = std::floor((lo_y - options.padding_m) / resolution_m) * resolution_m;
  map.width = static_cast<int>(std::ceil((hi_x + options.padding_m - map.origin_x_m) / resolution_m));
  map.height = static_cast<int>(std::ceil((hi_y + options.padding_m - map.origin_y_m) / resolution_m));
  const size_t cells = static_cast<size_t>(map.width) * map.height;
  std::vector<float> log_odds(cells, 0.0f);
  std::vector<uint8_t> seen(cells, 0);
  const auto lo = static_cast<float>(options.min_log_odds);
  const auto hi = static_cast<float>(options.max_log_odds);
  const auto miss = static_cast<float>(options.miss_log_odds);
  const auto hit = static_cast<float>(options.hit_log_odds);
  auto update = [&](int x, int y, float delta) {
    const size_t i = static_cast<size_t>(y) * map.width + x;
    log_odds[i] = std::clamp(log_odds[i] + delta, lo, hi);
    seen[i] = 1;
  };
  for (const Ray& r : rays) {
    int x0, y0, x1, y1;
    map.WorldToCell(r.ox, r.oy, &x0, &y0);
    map.WorldToCell(r.ex, r.ey, &x1, &y1);
    TraceRay(x0, y0, x1, y1, [&](int x, int y) { update(x, y, miss); });
    update(x1, y1, r.hit ? hit : miss);
  }
  map.cells.assign(cells, grid::GridMap::kUnknown);
  for (size_t i = 0; i < cells; ++i) {
    if (!seen[i]) continue;
    if (log_odds[i] < options.free_log_odds_threshold) {
      map.cells[i] = grid::GridMap::kFree;
    } else {
      const double p = 1.0 / (1.0 + std::exp(-log_odds[i]));
      map.cells[i] = static_cast<int8_t>(std::clamp(static_cast<int>(std::lround(100.0 * p)), 1, 100));
    }
  }
  return map;
}

}  // namespace explore::slam
