#pragma once
// An occupancy grid in ROS OccupancyGrid conventions, and its decomposition into boxes.

#include <cstdint>
#include <vector>

#include "explore/grid/geometry.hpp"

namespace explore::grid {

/// Occupancy grid: cells are -1 unknown, 0 free, 1..100 occupied probability (DESIGN.md).
/// Row-major with row 0 at the lowest y, like nav_msgs/OccupancyGrid.
struct GridMap {
  static constexpr int8_t kUnknown = -1;
  static constexpr int8_t kFree = 0;
  static constexpr int8_t kOccupied = 100;

  int width = 0;               ///< cells along x
  int height = 0;              ///< cells along y
  double resolution_m = 0.05;  ///< edge length of a cell, metres
  double origin_x_m = 0.0;     ///< world x of the outer corner of cell (0, 0), metres
  double origin_y_m = 0.0;     ///< world y of the outer corner of cell (0, 0), metres
  std::vector<int8_t> cells;   ///< width * height values

  int8_t at(int cx, int cy) const { return cells[static_cast<size_t>(cy) * width + cx]; }
  bool InBounds(int cx, int cy) const { return cx >= 0 && cy >= 0 && cx < width && cy < height; }
  /// Cell containing the world point (x, y) in metres; may be out of bounds.
  void WorldToCell(double x, double y, int* cx, int* cy) const;
  /// World coordinates in metres of the centre of cell (cx, cy).
  void CellCenter(int cx, int cy, double* x, double* y) const;
  /// World box covering the whole grid, metres.
  Box2 Bounds() const;
  /// Number of cells with value 0.
  int CountFree() const;
};

/// True when the cell holding the world point (x_m, y_m) is known and no frontier cell (free:
/// 0 <= value < occupied_threshold, with an unknown 4-neighbour or one beyond the grid) has its
/// centre within radius_m of that cell's centre, metres: everything around the point has been
/// seen. False for a point beyond the grid.
bool TargetExplored(const GridMap& map, double x_m, double y_m, double radius_m,
                    int occupied_threshold);

/// The map grown by `cells` unknown cells on every side (same resolution, origin moved).
GridMap PadMap(const GridMap& map, int cells);

/// map grown with unknown cells on the sides needed so the world point (x_m, y_m) lies inside
/// (unchanged if it does already), metres.
GridMap GrowToCover(const GridMap& map, double x_m, double y_m);

/// Covers every cell that blocks motion (occupied, and unknown when unknown_blocks) with
/// axis-aligned boxes: horizontal runs of blocking cells merged with identical runs in the rows
/// above. Walls of a drawn map become a few boxes each instead of one box per cell.
std::vector<Box2> MergeBlockingCells(const GridMap& map, bool unknown_blocks);

}  // namespace explore::grid
