#include "explore/nav/path_smoother.hpp"

#include <gtest/gtest.h>

#include "explore/nav/astar_planner.hpp"

namespace explore::nav {
namespace {

Costmap Room(bool wall) {
  grid::GridMap m;
  m.width = 40;
  m.height = 40;
  m.resolution_m = 0.1;
  m.cells.assign(1600, 0);
  if (wall)
    for (int y = 0; y < 30; ++y) m.cells[y * 40 + 20] = 100;  // a wall with a gap at the top
  CostmapOptions o;
  o.inscribed_radius_m = 0.1;
  o.inflation_radius_m = 0.3;
  Costmap c(o);
  c.SetMap(m);
  return c;
}

TEST(PathSmoother, OpenSpaceBecomesAStraightLine) {
  Costmap c = Room(false);
  AStarPlanner astar;
  const PlanResult plan = astar.PlanCells(c, {2, 2}, {37, 20});
  ASSERT_TRUE(plan.ok());
  const auto path = SmoothPath(c, plan.cells, {0.1});
  ASSERT_GE(path.size(), 2u);
  const Eigen::Vector2d a = path.front(), b = path.back();
  double len = 0.0;
  for (size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  EXPECT_NEAR(len, (b - a).norm(), 1e-9);  // nothing left of the staircase
  EXPECT_LT(len, plan.length_m);
  for (size_t i = 1; i < path.size(); ++i) EXPECT_LE((path[i] - path[i - 1]).norm(), 0.1 + 1e-9);
}

TEST(PathSmoother, NeverCutsThroughOrCloserToWalls) {
  Costmap c = Room(true);
  AStarPlanner astar;
  const PlanResult plan = astar.PlanCells(c, {5, 5}, {35, 5});
  ASSERT_TRUE(plan.ok());
  // What the plan touches: its cells, and at each diagonal step the two cells beside the
  // corner it passes (a point of the smoothed path can lie exactly on such a corner).
  uint8_t worst_plan = 0;
  for (size_t i = 1; i < plan.cells.size(); ++i) {
    worst_plan = std::max(worst_plan, MaxCostOnSegment(c, plan.cells[i - 1], plan.cells[i]));
  }
  const auto path = SmoothPath(c, plan.cells);
  for (const auto& p : path) {
    int cx, cy;
    c.WorldToCell(p.x(), p.y(), &cx, &cy);
    EXPECT_TRUE(c.Traversable(cx, cy));
    EXPECT_LE(c.cost(cx, cy), worst_plan);
  }
}

TEST(PathSmoother, SegmentCostSeesCornerCells) {
  Costmap c = Room(true);
  EXPECT_EQ(MaxCostOnSegment(c, {19, 5}, {21, 7}), Costmap::kLethal);  // crosses the wall
  EXPECT_LT(MaxCostOnSegment(c, {5, 35}, {35, 35}), Costmap::kInscribed);  // over the gap
}

}  // namespace
}  // namespace explore::nav
