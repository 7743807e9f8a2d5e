#pragma once
// A navigation costmap in costmap_2d conventions: the static map and the live scan as lethal
// cells, inflated by the robot's inscribed radius and a decaying cost out to the inflation radius.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/grid/grid_map.hpp"

namespace explore::nav {

/// Costmap options (config/nav.yaml, `costmap:`).
struct CostmapOptions {
  /// A robot centre closer than this to an obstacle cell's near edge collides, m (default:
  /// the TEB footprint circles' radius for the default hull, as nav::ApplyFootprint sets it)
  double inscribed_radius_m = 0.1055;
  double inflation_radius_m = 0.5;    ///< decaying cost out to this distance from obstacles
  double cost_scaling_factor = 10.0;  ///< decay rate of the inflation cost, 1/m
  int occupied_threshold = 65;        ///< map values >= this (of 100) are obstacles
  /// Plan through unknown cells (the thesis does: goals lie at or beyond the frontier).
  bool unknown_is_traversable = true;
  int unknown_cost = 20;              ///< cost of a traversable unknown cell, 0..252
  /// Unknown space added around the map, metres: a growing SLAM map covers only what was seen,
  /// and goals just beyond it must still be plannable.
  double unknown_padding_m = 0.0;
};

/// The 8 grid moves, direction k = (kMoveDx[k], kMoveDy[k]): +x, -x, +y, -y, then the
/// diagonals (+x+y), (-x+y), (+x-y), (-x-y).
inline constexpr int kMoveDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
inline constexpr int kMoveDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};

/// Cells [x0, x1] x [y0, y1] (inclusive) of a map.
struct CellBox {
  int x0, y0, x1, y1;
};

/// Merges boxes until no two of them, grown by pad cells on every side, cover less area
/// apart than the one box round both (work that scales with a grown box's area: an EDT).
void MergeBoxes(std::vector<CellBox>* boxes, int pad);

/// Cell costs: 0 free, 1..252 inflated, 253 inscribed (collision for the robot centre),
/// 254 lethal, 255 unknown and not traversable. Also keeps the Euclidean distance from each cell
/// to the nearest obstacle, in metres, capped at inflation_radius_m + one cell.
class Costmap {
 public:
  static constexpr uint8_t kFree = 0;
  static constexpr uint8_t kMaxNonLethal = 252;
  static constexpr uint8_t kInscribed = 253;
  static constexpr uint8_t kLethal = 254;
  static constexpr uint8_t kNoInformation = 255;

  explicit Costmap(CostmapOptions options = {});

  /// Sets the static layer. A map of the same geometry as the last one is updated incrementally:
  /// only the window around the changed cells is re-inflated. Returns the number of cells whose
  /// cost was recomputed.
  int64_t SetMap(const grid::GridMap& map);

  /// Replaces the scan obstacle layer with these world points (metres); incremental like SetMap.
  int64_t SetScanObstacles(const std::vector<Eigen::Vector2d>& points_m);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  double origin_x_m() const { return origin_x_m_; }
  double origin_y_m() const { return origin_y_m_; }
  const CostmapOptions& options() const { return options_; }

  bool InBounds(int cx, int cy) const { return cx >= 0 && cy >= 0 && cx < width_ && cy < height_; }
  uint8_t cost(int cx, int cy) const { return padded_[Index(cx, cy)]; }
  /// Distance in metres from cell (cx, cy) to the nearest obstacle cell, capped.
  float distance_m(int cx, int cy) const { return distance_[static_cast<size_t>(cy) * width_ + cx]; }
  /// Row-major distance field, width x height, metres.
  const std::vector<float>& distance_field() const { return distance_; }
  /// Cell containing the world point; may be out of bounds.
  void WorldToCell(double x, double y, int* cx, int* cy) const;
  void CellCenter(int cx, int cy, double* x, double* y) const;
  /// True when the robot centre may stand in the cell.
  bool Traversable(int cx, int cy) const { return InBounds(cx, cy) && cost(cx, cy) < kInscribed; }

  /// Costs with a one-cell border of kLethal around the map, row stride width() + 2, so planners
  /// can read all 8 neighbours of any map cell without bounds checks.
  const uint8_t* padded_costs() const { return padded_.data(); }
  int padded_stride() const { return width_ + 2; }
  /// Per padded cell, bit k set when the move in direction k (kMoveDx/kMoveDy) out of it is
  /// legal for the robot centre: the target cell is traversable and, for a diagonal, so are both
  /// cells beside it (no corner cutting). Kept up to date with the costs, so a planner reads one
  /// byte per expansion instead of eight costs.
  const uint8_t* padded_moves() const { return moves_.data(); }
  /// Index into padded_costs() of map cell (cx, cy).
  int Index(int cx, int cy) const { return (cy + 1) * (width_ + 2) + cx + 1; }

  /// Costs as an OccupancyGrid-style array (row-major, -1 unknown, 0..100), e.g. for ~costmap.
  std::vector<int8_t> ToOccupancy() const;

 private:
  void Resize(const grid::GridMap& map);
  /// Recomputes distances and costs of the cells in [x0, x1) x [y0, y1).
  int64_t Reinflate(int x0, int y0, int x1, int y1);
  /// Recomputes padded_moves() of the map cells in [x0, x1) x [y0, y1) (clamped to the map).
  void UpdateMoves(int x0, int y0, int x1, int y1);
  /// How far an obstacle's cost reaches, m: the inflation radius, or the inscribed radius
  /// where that is larger (a costmap without inflation still keeps the footprint clear).
  double ReachM() const {
    return std::max(options_.inflation_radius_m, options_.inscribed_radius_m);
  }
  /// ReachM in whole cells, plus one.
  int ReachCells() const { return static_cast<int>(std::ceil(ReachM() / resolution_m_)) + 1; }
  bool Blocking(size_t i) const { return static_layer_[i] == kLethal || scan_layer_[i] != 0; }

  CostmapOptions options_;
  int width_ = 0, height_ = 0;
  double resolution_m_ = 0.05, origin_x_m_ = 0.0, origin_y_m_ = 0.0;
  std::vector<uint8_t> static_layer_;  // kLethal, kNoInformation or kFree per cell
  std::vector<uint8_t> scan_layer_;    // 1 where a scan endpoint fell
  std::vector<size_t> scan_cells_;
  std::vector<float> distance_;
  std::vector<uint8_t> padded_;
  std::vector<uint8_t> moves_;  // padded like padded_; 0 on the border
  // By squared distance in cells (0 .. the cap's square + 1): distance in metres and cost.
  std::vector<float> distance_by_sq_;
  std::vector<uint8_t> cost_by_sq_;
};

}  // namespace explore::nav
