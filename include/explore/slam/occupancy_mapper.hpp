#pragma once
// Occupancy grid from optimised keyframes by log-odds ray casting.

#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/grid/grid_map.hpp"
#include "explore/slam/scan.hpp"

namespace explore::slam {

struct OccupancyMapperOptions {
  /// Log-odds added to a cell that holds a beam endpoint (0.85: p = 0.7).
  double hit_log_odds = 0.85;
  /// Log-odds added to a cell a beam passes through (-0.4: p = 0.4).
  double miss_log_odds = -0.4;
  /// Clamp of the accumulated log-odds, so that a changed scene can be relearned.
  double min_log_odds = -2.0;
  double max_log_odds = 3.5;
  /// Observed cells with log-odds below this are free (0); the others carry their occupancy
  /// probability as 1..100.
  double free_log_odds_threshold = 0.0;
  /// Unknown border kept around the observed area, metres.
  double padding_m = 0.5;
};

/// Ray casts every scan from its pose (robot frame -> world, metres and radians) into a grid of
/// resolution_m: free cells along each beam, an occupied cell at each endpoint; misses clear
/// free space only. Cells never observed are unknown (-1).
grid::GridMap BuildOccupancyGrid(const std::vector<Pose2>& poses,
                                 const std::vector<const PointScan*>& scans, double resolution_m,
                                 const OccupancyMapperOptions& options);

}  // namespace explore::slam
