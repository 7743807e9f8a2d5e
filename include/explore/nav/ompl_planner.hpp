#pragma once
// A sampling-based global planner on the same costmap: OMPL's informed RRT* in the plane, with
// the same typed outcomes as the A* planner, for comparison and for maps where grids are coarse.

#include "explore/nav/astar_planner.hpp"
#include "explore/nav/costmap.hpp"

namespace explore::nav {

struct OmplOptions {
  double time_budget_s = 0.2;     ///< planning time; the best path so far is returned (0, inf)
  double range_m = 0.5;           ///< longest tree edge (0, inf)
  double check_resolution_m = 0.025;  ///< spacing of collision checks along an edge (0, inf)
  double max_cost = 200;          ///< cells costlier than this (of 252) count as obstacles
  unsigned int seed = 1;          ///< OMPL's random seed, for repeatable plans
};

/// Plans with OMPL's InformedRRT* between world points; the result's path_m holds the tree's
/// waypoints (cells holds their cells), cost and length_m are both the Euclidean length.
PlanResult PlanWithOmpl(const Costmap& costmap, const Eigen::Vector2d& start_m,
                        const Eigen::Vector2d& goal_m, const OmplOptions& options = {});

}  // namespace explore::nav
