#include "explore/nav/costmap.hpp"

#include <algorithm>
#include <cmath>

namespace explore::nav {

Costmap::Costmap(CostmapOptions options) : options_(options) {}

void Costmap::WorldToCell(double x, double y, int* cx, int* cy) const {
  *cx = static_cast<int>(std::floor((x - origin_x_m_) / resolution_m_));
  *cy = static_cast<int>(std::floor((y - origin_y_m_) / resolution_m_));
}

void Costmap::CellCenter(int cx, int cy, double* x, double* y) const {
  *x = origin_x_m_ + (cx + 0.5) * resolution_m_;
  *y = origin_y_m_ + (cy + 0.5) * resolution_m_;
}

void Costmap::Resize(const grid::GridMap& map) {
  width_ = map.width;
  height_ = map.height;
  resolution_m_ = map.resolution_m;
  origin_x_m_ = map.origin_x_m;
  origin_y_m_ = map.origin_y_m;
  const size_t n = static_cast<size_t>(width_) * height_;
  static_layer_.assign(n, kFree);
  scan_layer_.assign(n, 0);
  scan_cells_.clear();
  distance_.assign(n, 0.0f);
  padded_.assign(static_cast<size_t>(width_ + 2) * (height_ + 2), kLethal);
  moves_.assign(padded_.size(), 0);
  // Distance and cost of every whole-cell squared distance up to the cap, and one entry past
  // it for everything farther.
  const float cap = static_cast<float>(ReachM() + resolution_m_);
  const double k = options_.cost_scaling_factor, inscribed = options_.inscribed_radius_m;
  const int cap_cells = static_cast<int>(std::ceil(cap / resolution_m_));
  distance_by_sq_.resize(static_cast<size_t>(cap_cells) * cap_cells + 2);
  cost_by_sq_.resize(distance_by_sq_.size());
  for (size_t s = 0; s < distance_by_sq_.size(); ++s) {
    const float dist =
        std::min(cap, static_cast<float>(std::sqrt(static_cast<double>(s)) * resolution_m_));
    distance_by_sq_[s] = dist;
    // Costs go by the clearance to the obstacle cell's near edge, not its centre: the local
    // planner's collision check does the same, so every cell the global planner may cross is
    // one the local planner will drive.
    const double clearance = dist - 0.5 * resolution_m_;
    if (dist == 0.0f) {
      cost_by_sq_[s] = kLethal;
    } else if (clearance <= inscribed) {
      cost_by_sq_[s] = kInscribed;
    } else if (clearance <= options_.inflation_radius_m) {
      cost_by_sq_[s] = static_cast<uint8_t>(
          std::lround(kMaxNonLethal * std::exp(-k * (clearance - inscribed))));
    } else {
      cost_by_sq_[s] = kFree;
    }
  }
}

int64_t Costmap::SetMap(const grid::GridMap& unpadded) {
  const grid::GridMap map = grid::PadMap(
      unpadded, static_cast<int>(std::ceil(options_.unknown_padding_m / unpadded.resolution_m)));
  const bool same_geometry = map.width == width_ && map.height == height_ &&
                             map.resolution_m == resolution_m_ && map.origin_x_m == origin_x_m_ &&
                             map.origin_y_m == origin_y_m_ && !static_layer_.empty();
  if (!same_geometry) Resize(map);
  int x0 = width_, y0 = height_, x1 = -1, y1 = -1;
  for (int cy = 0; cy < height_; ++cy) {
    for (int cx = 0; cx < width_; ++cx) {
      const size_t i = static_cast<size_t>(cy) * width_ + cx;
      const int8_t v = map.cells[i];
      const uint8_t layer = v >= options_.occupied_threshold ? kLethal
                            : v < 0                          ? kNoInformation
                                                             : kFree;
      if (same_geometry && layer == static_layer_[i]) continue;
      static_layer_[i] = layer;
      x0 = std::min(x0, cx);
      y0 = std::min(y0, cy);
      x1 = std::max(x1, cx);
      y1 = std::max(y1, cy);
    }
  }
  if (!same_geometry) return Reinflate(0, 0, width_, height_);
  if (x1 < 0) return 0;
  const int r = ReachCells();
  return Reinflate(x0 - r, y0 - r, x1 + 1 + r, y1 + 1 + r);
}

int64_t Costmap::SetScanObstacles(const std::vector<Eigen::Vector2d>& points_m) {
  if (static_layer_.empty()) return 0;
  std::vector<size_t> cells;
  cells.reserve(points_m.size());
  for (const auto& p : points_m) {
    int cx, cy;
    WorldToCell(p.x(), p.y(), &cx, &cy);
    if (InBounds(cx, cy)) cells.push_back(static_cast<size_t>(cy) * width_ + cx);
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  if (cells == scan_cells_) return 0;
  // Only cells entering or leaving the layer whose blocking state flips change distances and
  // costs; most endpoints fall on walls the static layer already holds. Both lists are sorted.
  std::vector<CellBox> flipped;
  auto flips = [&](size_t i) {
    if (static_layer_[i] == kLethal) return;
    const int cx = static_cast<int>(i % width_), cy = static_cast<int>(i / width_);
    flipped.push_back({cx, cy, cx, cy});
  };
  size_t a = 0, b = 0;
  while (a < scan_cells_.size() || b < cells.size()) {
    if (b == cells.size() || (a < scan_cells_.size() && scan_cells_[a] < cells[b])) {
      scan_layer_[scan_cells_[a]] = 0;
      flips(scan_cells_[a++]);
    } else if (a == scan_cells_.size() || cells[b] < scan_cells_[a]) {
      scan_layer_[cells[b]] = 1;
      flips(cells[b++]);
    } else {  // in both: unchanged
      ++a;
      ++b;
    }
  }
  scan_cells_ = std::move(cells);
  // A scan's flips lie along the walls in view, often in a few groups metres apart: one
  // window each costs less than one window round them all. The EDT of a window reaches 2r
  // past its flips (the window r, the obstacles that reach it r more).
  const int r = ReachCells();
  MergeBoxes(&flipped, 2 * r);
  int64_t recomputed = 0;
  for (const CellBox& f : flipped) {
    recomputed += Reinflate(f.x0 - r, f.y0 - r, f.x1 + 1 + r, f.y1 + 1 + r);
  }
  return recomputed;
}

void MergeBoxes(std::vector<CellBox>* boxes, int pad) {
  auto area = [pad](const CellBox& b) {
    return static_cast<int64_t>(b.x1 - b.x0 + 1 + 2 * pad) * (b.y1 - b.y0 + 1 + 2 * pad);
  };
  std::vector<CellBox>& v = *boxes;
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < v.size(); ++i) {
      for (size_t j = i + 1; j < v.size();) {
        const CellBox u{std::min(v[i].x0, v[j].x0), std::min(v[i].y0, v[j].y0),
                        std::max(v[i].x1, v[j].x1), std::max(v[i].y1, v[j].y1)};
        if (area(u) <= area(v[i]) + area(v[j])) {
          v[i] = u;
          v[j] = v.back();
          v.pop_back();
          merged = true;
        } else {
          ++j;
        }
      }
    }
  }
}

int64_t Costmap::Reinflate(int x0, int y0, int x1, int y1) {
  x0 = std::max(0, x0);
  y0 = std::max(0, y0);
  x1 = std::min(width_, x1);
  y1 = std::min(height_, y1);
  if (x0 >= x1 || y0 >= y1) return 0;
  // Obstacles that can reach the window lie within r cells of it.
  const int r = ReachCells();
  const int ex0 = std::max(0, x0 - r), ey0 = std::max(0, y0 - r);
  const int ex1 = std::min(width_, x1 + r), ey1 = std::min(height_, y1 + r);
  const int ew = ex1 - ex0, eh = ey1 - ey0;
  // Squared distances in whole cells, wanted only up to far_sq: everything farther maps to the
  // tables' last entry. Capping every value at far_sq + 1 leaves the minima at or below far_sq
  // exact, so the transform is two sweeps per column (distance to the nearest blocking cell)
  // and, per row, a minimum over the |dx| <= max_dx offsets that can still beat the cap.
  const int far_sq = static_cast<int>(distance_by_sq_.size()) - 1;
  const int capped = far_sq + 1;
  const int max_dx = static_cast<int>(std::floor(std::sqrt(static_cast<double>(far_sq))));
  std::vector<int> sq(static_cast<size_t>(ew) * eh);
  std::vector<int> run(ew);  // cells since the last blocking one in the column
  for (int y = 0; y < eh; ++y) {
    const size_t row = static_cast<size_t>(y + ey0) * width_ + ex0;
    int* out = &sq[static_cast<size_t>(y) * ew];
    for (int x = 0; x < ew; ++x) {
      run[x] = Blocking(row + x) ? 0 : (y == 0 ? capped : std::min(run[x] + 1, capped));
      out[x] = run[x];
    }
  }
  std::fill(run.begin(), run.end(), capped);
  for (int y = eh - 1; y >= 0; --y) {
    int* out = &sq[static_cast<size_t>(y) * ew];
    for (int x = 0; x < ew; ++x) {
      run[x] = out[x] == 0 ? 0 : std::min(run[x] + 1, capped);
      const int dist = std::min(out[x], run[x]);
      out[x] = std::min(dist * dist, capped);
    }
  }
  std::vector<int> padded_row(ew + 2 * max_dx, capped), best(ew);
  for (int y = 0; y < eh; ++y) {
    int* out = &sq[static_cast<size_t>(y) * ew];
    std::copy(out, out + ew, padded_row.begin() + max_dx);
    std::copy(out, out + ew, best.begin());
    for (int dx = 1; dx <= max_dx; ++dx) {
      const int* left = padded_row.data() + max_dx - dx;
      const int* right = padded_row.data() + max_dx + dx;
      for (int x = 0; x < ew; ++x) {
        best[x] = std::min(best[x], std::min(left[x], right[x]) + dx * dx);
      }
    }
    std::copy(best.begin(), best.end(), out);
  }
  const int unknown_cost = std::clamp(options_.unknown_cost, 0, static_cast<int>(kMaxNonLethal));
  // Cells whose traversability flips: only around them do the legal moves change.
  int fx0 = x1, fy0 = y1, fx1 = x0 - 1, fy1 = y0 - 1;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const size_t i = static_cast<size_t>(y) * width_ + x;
      // Squared distances are whole cells; beyond the tables everything is capped and free.
      const size_t s = static_cast<size_t>(
          std::min(far_sq, sq[static_cast<size_t>(y - ey0) * ew + x - ex0]));
      distance_[i] = distance_by_sq_[s];
      uint8_t c = cost_by_sq_[s];
      if (static_layer_[i] == kNoInformation && c < kInscribed) {
        c = options_.unknown_is_traversable ? static_cast<uint8_t>(std::max<int>(c, unknown_cost))
                                            : kNoInformation;
      }
      uint8_t& cell = padded_[Index(x, y)];
      if ((cell < kInscribed) != (c < kInscribed)) {
        fx0 = std::min(fx0, x);
        fy0 = std::min(fy0, y);
        fx1 = std::max(fx1, x);
        fy1 = std::max(fy1, y);
      }
      cell = c;
    }
  }
  // A cell's moves depend on its 8 neighbours, so the ring around the flips changes too.
  if (fx1 >= fx0) UpdateMoves(fx0 - 1, fy0 - 1, fx1 + 2, fy1 + 2);
  return static_cast<int64_t>(x1 - x0) * (y1 - y0);
}

void Costmap::UpdateMoves(int x0, int y0, int x1, int y1) {
  x0 = std::max(0, x0);
  y0 = std::max(0, y0);
  x1 = std::min(width_, x1);
  y1 = std::min(height_, y1);
  const int stride = padded_stride();
  int offsets[8];
  for (int k = 0; k < 8; ++k) offsets[k] = kMoveDy[k] * stride + kMoveDx[k];
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const int i = Index(x, y);
      unsigned free = 0;
      for (int k = 0; k < 8; ++k) {
        free |= static_cast<unsigned>(padded_[i + offsets[k]] < kInscribed) << k;
      }
      // Diagonal k >= 4 moves by (kMoveDx[k], kMoveDy[k]) and needs the straight moves along
      // both: +x is 0 and -x 1, +y is 2 and -y 3.
      auto beside = [free](int a, int b) { return (free >> a) & (free >> b) & 1u; };
      const unsigned diagonals =
          beside(0, 2) << 4 | beside(1, 2) << 5 | beside(0, 3) << 6 | beside(1, 3) << 7;
      moves_[i] = static_cast<uint8_t>(free & (0x0fu | diagonals));
    }
  }
}

std::vector<int8_t> Costmap::ToOccupancy() const {
  std::vector<int8_t> out(static_cast<size_t>(width_) * height_);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const uint8_t c = cost(x, y);
      out[static_cast<size_t>(y) * width_ + x] =
          c == kNoInformation ? -1 : static_cast<int8_t>(std::lround(c * 100.0 / kLethal));
    }
  }
  return out;
}

}  // namespace explore::nav
