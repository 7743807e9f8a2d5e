#pragma once
// Exact 2D ray casting against axis-aligned boxes, accelerated by a uniform grid of bins.

#include <cstdint>
#include <vector>

#include "explore/grid/geometry.hpp"

namespace explore::sim {

/// Casts rays against a fixed set of boxes. Each bin of a uniform grid lists the boxes that
/// overlap it; a ray walks the bins in order (Amanatides-Woo) and slab-tests their boxes, so the
/// first hit is exact to floating point and the cost grows with the distance, not the box count.
/// Thread-safe for concurrent casts.
class BoxRayCaster {
 public:
  /// @param boxes     obstacles, world frame, metres
  /// @param bin_size_m edge of a bin, metres (about the typical wall spacing works well)
  explicit BoxRayCaster(std::vector<Box2> boxes, double bin_size_m = 0.5);

  /// Distance in metres from (ox, oy) along the unit direction (dx, dy) to the first box
  /// surface, 0 if the origin lies inside a box, +inf if nothing is hit within max_range_m.
  double Cast(double ox, double oy, double dx, double dy, double max_range_m) const;

  /// Casts n rays from (ox, oy) at world angles yaw + angle_min + i * angle_increment (rad);
  /// writes distances (metres, +inf for no hit) to out[0..n).
  void CastFan(double ox, double oy, double yaw, double angle_min, double angle_increment, int n,
               double max_range_m, float* out) const;

  /// Distance in metres from (x, y) to the nearest box, capped at max_distance_m.
  double DistanceToNearest(double x, double y, double max_distance_m) const;

  const std::vector<Box2>& boxes() const { return boxes_; }

 private:
  double CastInGrid(double ox, double oy, double dx, double dy, double max_range_m) const;

  std::vector<Box2> boxes_;
  double bin_size_m_;
  double inv_bin_;
  double min_x_ = 0.0, min_y_ = 0.0;  // lower corner of bin (0, 0)
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> bin_begin_;  // CSR: boxes of bin b are items_[bin_begin_[b] .. [b+1])
  std::vector<uint32_t> items_;
};

}  // namespace explore::sim
