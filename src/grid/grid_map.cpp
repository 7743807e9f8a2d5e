#include "explore/grid/grid_map.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace explore::grid {

void GridMap::WorldToCell(double x, double y, int* cx, int* cy) const {
  *cx = static_cast<int>(std::floor((x - origin_x_m) / resolution_m));
  *cy = static_cast<int>(std::floor((y - origin_y_m) / resolution_m));
}

void GridMap::CellCenter(int cx, int cy, double* x, double* y) const {
  *x = origin_x_m + (cx + 0.5) * resolution_m;
  *y = origin_y_m + (cy + 0.5) * resolution_m;
}

Box2 GridMap::Bounds() const {
  return {origin_x_m, origin_y_m, origin_x_m + width * resolution_m,
          origin_y_m + height * resolution_m};
}

int GridMap::CountFree() const {
  int n = 0;
  for (int8_t v : cells) n += (v == kFree);
  return n;
}

bool TargetExplored(const GridMap& map, double x_m, double y_m, double radius_m,
                    int occupied_threshold) {
  int gx, gy;
  map.WorldToCell(x_m, y_m, &gx, &gy);
  if (!map.InBounds(gx, gy) || map.at(gx, gy) == GridMap::kUnknown) return false;
  const double r_cells = radius_m / map.resolution_m;
  const int r = static_cast<int>(std::floor(r_cells));
  auto unknown = [&](int x, int y) { return !map.InBounds(x, y) || map.at(x, y) < 0; };
  for (int y = std::max(0, gy - r); y <= std::min(map.height - 1, gy + r); ++y) {
    for (int x = std::max(0, gx - r); x <= std::min(map.width - 1, gx + r); ++x) {
      if ((x - gx) * (x - gx) + (y - gy) * (y - gy) > r_cells * r_cells) continue;
      const int8_t v = map.at(x, y);
      const bool free = v >= 0 && v < occupied_threshold;
      if (free && (unknown(x + 1, y) || unknown(x - 1, y) || unknown(x, y + 1) ||
                   unknown(x, y - 1))) {
        return false;
      }
    }
  }
  return true;
}

namespace {

// map with unknown cells added on each side (counts in cells), the world position unchanged.
GridMap Extend(const GridMap& map, int left, int bottom, int right, int top) {
  GridMap out;
  out.width = map.width + left + right;
  out.height = map.height + bottom + top;
  out.resolution_m = map.resolution_m;
  out.origin_x_m = map.origin_x_m - left * map.resolution_m;
  out.origin_y_m = map.origin_y_m - bottom * map.resolution_m;
  out.cells.assign(static_cast<size_t>(out.width) * out.height, GridMap::kUnknown);
  for (int y = 0; y < map.height; ++y) {
    std::copy(map.cells.begin() + static_cast<size_t>(y) * map.width,
              map.cells.begin() + static_cast<size_t>(y + 1) * map.width,
              out.cells.begin() + static_cast<size_t>(y + bottom) * out.width + left);
  }
  return out;
}

}  // namespace

GridMap PadMap(const GridMap& map, int cells) {
  if (cells <= 0) return map;
  return Extend(map, cells, cells, cells, cells);
}

GridMap GrowToCover(const GridMap& map, double x_m, double y_m) {
  int cx, cy;
  map.WorldToCell(x_m, y_m, &cx, &cy);
  if (map.InBounds(cx, cy)) return map;
  return Extend(map, std::max(0, -cx), std::max(0, -cy), std::max(0, cx - (map.width - 1)),
                std::max(0, cy - (map.height - 1)));
}

std::vector<Box2> MergeBlockingCells(const GridMap& map, bool unknown_blocks) {
  auto blocks = [&](int8_t v) { return v > GridMap::kFree || (unknown_blocks && v == GridMap::kUnknown); };
  struct Open {
    int y0;
  };
  std::vector<Box2> boxes;
  const double r = map.resolution_m;
  auto close = [&](int x0, int x1, int y0, int y1) {
    boxes.push_back({map.origin_x_m + x0 * r, map.origin_y_m + y0 * r, map.origin_x_m + x1 * r,
                     map.origin_y_m + y1 * r});
  };
  // Runs [x0, x1) open since row y0; a run continues while the next row has exactly the same run.
  std::map<std::pair<int, int>, Open> open;
  for (int y = 0; y <= map.height; ++y) {
    std::map<std::pair<int, int>, Open> next;
    if (y < map.height) {
      for (int x = 0; x < map.width;) {
        if (!blocks(map.at(x, y))) {
          ++x;
          continue;
        }
        int x1 = x;
        while (x1 < map.width && blocks(map.at(x1, y))) ++x1;
        const auto key = std::make_pair(x, x1);
        auto it = open.find(key);
        if (it != open.end()) {
          next.emplace(key, it->second);
          open.erase(it);
        } else {
          next.emplace(key, Open{y});
        }
        x = x1;
      }
    }
    for (const auto& [key, o] : open) close(key.first, key.second, o.y0, y);
    open = std::move(next);
  }
  return boxes;
}

}  // namespace explore::grid
