#include "explore/nav/path_smoother.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace explore::nav {

uint8_t MaxCostOnSegment(const Costmap& costmap, const Eigen::Vector2i& a,
                         const Eigen::Vector2i& b) {
  // Supercover traversal (Amanatides-Woo from centre to centre): every cell the segment enters.
  int x = a.x(), y = a.y();
  const int dx = b.x() - a.x(), dy = b.y() - a.y();
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  const int nx = std::abs(dx), ny = std::abs(dy);
  uint8_t worst = 0;
  auto visit = [&](int cx, int cy) {
    worst = costmap.InBounds(cx, cy) ? std::max(worst, costmap.cost(cx, cy)) : Costmap::kLethal;
  };
  visit(x, y);
  for (int ix = 0, iy = 0; ix < nx || iy < ny;) {
    // Compare (ix + 0.5) / nx with (iy + 0.5) / ny without division.
    const long lhs = (2L * ix + 1) * ny, rhs = (2L * iy + 1) * nx;
    if (lhs == rhs) {  // through a corner: both neighbours count
      visit(x + sx, y);
      visit(x, y + sy);
      x += sx;
      y += sy;
      ++ix;
      ++iy;
    } else if (lhs < rhs) {
      x += sx;
      ++ix;
    } else {
      y += sy;
      ++iy;
    }
    visit(x, y);
  }
  return worst;
}

std::vector<Eigen::Vector2d> SmoothPath(const Costmap& costmap,
                                        const std::vector<Eigen::Vector2i>& cells,
                                        const PathSmootherOptions& options) {
  if (cells.empty()) return {};
  auto centre = [&](const Eigen::Vector2i& c) {
    Eigen::Vector2d p;
    costmap.CellCenter(c.x(), c.y(), &p.x(), &p.y());
    return p;
  };
  std::vector<size_t> keep{0};
  size_t anchor = 0;
  while (anchor + 1 < cells.size()) {
    size_t best = anchor + 1;
    uint8_t replaced = std::max(costmap.cost(cells[anchor].x(), cells[anchor].y()),
                                costmap.cost(cells[best].x(), cells[best].y()));
    for (size_t j = anchor + 2; j < cells.size(); ++j) {
      replaced = std::max(replaced, costmap.cost(cells[j].x(), cells[j].y()));
      const uint8_t shortcut = MaxCostOnSegment(costmap, cells[anchor], cells[j]);
      if (shortcut >= Costmap::kInscribed || shortcut > replaced) break;
      best = j;
    }
    keep.push_back(best);
    anchor = best;
  }
  std::vector<Eigen::Vector2d> corners;
  for (size_t k : keep) corners.push_back(centre(cells[k]));
  return ResamplePolyline(corners, options.resample_step_m);
}

std::vector<Eigen::Vector2d> ResamplePolyline(const std::vector<Eigen::Vector2d>& points,
                                              double step_m) {
  std::vector<Eigen::Vector2d> out;
  if (points.empty()) return out;
  const double step = std::max(step_m, 1e-3);
  out.push_back(points.front());
  for (size_t k = 1; k < points.size(); ++k) {
    const Eigen::Vector2d a = points[k - 1], b = points[k];
    const int pieces = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    for (int i = 1; i <= pieces; ++i) out.push_back(a + (b - a) * (static_cast<double>(i) / pieces));
  }
  return out;
}

}  // namespace explore::nav
