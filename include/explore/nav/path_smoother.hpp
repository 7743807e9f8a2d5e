#pragma once
// Shortens a grid path before it goes to the local planner: string-pulling over line-of-sight
// shortcuts that never pass closer to obstacles than the path they replace, then resampling.

#include <Eigen/Core>

#include <vector>

#include "explore/nav/costmap.hpp"

namespace explore::nav {

struct PathSmootherOptions {
  double resample_step_m = 0.1;  ///< spacing of the output points (0, inf)
};

/// A shortcut from cell a to cell b is taken when every cell the straight segment touches is
/// traversable and costs no more than the costliest cell of the path it replaces.
/// @return world points (metres) from the first to the last cell centre, about resample_step_m
///         apart, always including both ends.
std::vector<Eigen::Vector2d> SmoothPath(const Costmap& costmap,
                                        const std::vector<Eigen::Vector2i>& cells,
                                        const PathSmootherOptions& options = {});

/// The polyline through points (metres) resampled about step_m apart, ends kept.
std::vector<Eigen::Vector2d> ResamplePolyline(const std::vector<Eigen::Vector2d>& points,
                                              double step_m);

/// The highest cost of the cells a straight segment between two cell centres touches, or
/// Costmap::kLethal when it leaves the map.
uint8_t MaxCostOnSegment(const Costmap& costmap, const Eigen::Vector2i& a, const Eigen::Vector2i& b);

}  // namespace explore::nav
