#pragma once
// Occupancy grid from optimised keyframes by log-odds ray casting.

#include <cstdint>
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

/// BuildOccupancyGrid for a growing list of keyframes, incrementally: while the keyframes it has
/// traced keep their poses (no optimisation moved them) and the resolution stays, only the new
/// ones are traced into the kept log-odds; otherwise it starts over. Rays are traced in the same
/// order either way, so the grid equals BuildOccupancyGrid's cell for cell. Cells are indexed on
/// the world lattice floor(x / resolution_m), so a grid that grows keeps its cells.
class OccupancyMapper {
 public:
  explicit OccupancyMapper(OccupancyMapperOptions options = {}) : options_(options) {}

  /// The grid of all scans (poses[k] for scans[k]).
  grid::GridMap Build(const std::vector<Pose2>& poses, const std::vector<const PointScan*>& scans,
                      double resolution_m);
  /// Forgets the kept log-odds.
  void Reset();
  /// How many Builds started over (for tests and statistics).
  int64_t rebuilds() const { return rebuilds_; }

 private:
  /// Traces one scan from its pose into the kept log-odds, growing them to cover it.
  void Trace(const Pose2& pose, const PointScan& scan);
  /// Makes the kept arrays cover lattice cells [x0, x1] x [y0, y1], keeping their contents.
  void Cover(int x0, int y0, int x1, int y1);

  OccupancyMapperOptions options_;
  double resolution_m_ = 0.0;
  std::vector<Pose2> traced_;  // poses of the scans traced so far, in order
  // Kept log-odds and observed flags over lattice cells [x0_, x0_ + w_) x [y0_, y0_ + h_).
  int x0_ = 0, y0_ = 0, w_ = 0, h_ = 0;
  std::vector<float> log_odds_;
  std::vector<uint8_t> seen_;
  // Extent of the beams traced so far (origins and ends), metres: sizes the grid. Set by
  // Reset, which the first Build calls.
  double lo_x_ = 0.0, lo_y_ = 0.0, hi_x_ = 0.0, hi_y_ = 0.0;
  int64_t rebuilds_ = 0;
};

}  // namespace explore::slam
