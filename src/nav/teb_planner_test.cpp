#include "explore/nav/teb/teb_planner.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "explore/nav/astar_planner.hpp"
#include "explore/nav/costmap.hpp"

namespace explore::nav::teb {
namespace {

// A 6 x 2 m corridor at 0.05 m, optionally with a pillar leaving a 0.75 m gap, or a wall
// across it with a 0.65 m door (the narrowest door of the shipped worlds).
grid::GridMap Corridor(bool pillar, bool door = false) {
  grid::GridMap m;
  m.width = 120;
  m.height = 40;
  m.resolution_m = 0.05;
  m.cells.assign(m.width * m.height, 0);
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      const bool wall = y < 2 || y >= m.height - 2 || x < 2 || x >= m.width - 2;
      const bool post = pillar && std::abs(x - 60) <= 3 && y >= 2 && y <= 22;
      // Door: wall at x = 3.0 m except y in [1.3, 1.95) m.
      const bool door_wall = door && (x == 60 || x == 61) && !(y >= 26 && y < 39);
      if (wall || post || door_wall) m.cells[y * m.width + x] = 100;
    }
  }
  return m;
}

// Drives a point robot by the planner's commands at 10 Hz; returns cycles to the goal.
int Drive(const grid::GridMap& map, const TebOptions& options, double* min_clearance) {
  Costmap costmap;
  costmap.SetMap(map);
  const DistanceField field(costmap.distance_field().data(), costmap.width(), costmap.height(),
                            costmap.resolution_m(), costmap.origin_x_m(), costmap.origin_y_m());
  AStarPlanner astar;
  Pose2 robot{0.5, 1.0, 0.0};
  const Pose2 goal{5.5, 1.0, M_PI / 2};
  const PlanResult plan = astar.Plan(costmap, {robot.x, robot.y}, {goal.x, goal.y});
  EXPECT_TRUE(plan.ok());
  TebPlanner teb(options);
  Twist2 velocity;
  *min_clearance = 1e9;
  for (int cycle = 0; cycle < 300; ++cycle) {
    const TebResult r = teb.Plan(robot, velocity, plan.path_m, goal, field);
    if (r.status == TebStatus::kGoalReached) return cycle;
    EXPECT_EQ(r.status, TebStatus::kOk) << "cycle " << cycle;
    const double dt = 0.1;
    robot = Compose(robot, Pose2{r.cmd.vx * dt, r.cmd.vy * dt, r.cmd.wz * dt});
    velocity = r.cmd;
    *min_clearance = std::min(*min_clearance, teb.Clearance(robot, field));
  }
  return -1;
}

TEST(TebPlanner, DrivesDownACorridorToTheGoalPose) {
  double clearance;
  const int cycles = Drive(Corridor(false), TebOptions{}, &clearance);
  ASSERT_GT(cycles, 0);
  EXPECT_LT(cycles, 150);  // 5 m at up to 1 m/s, with acceleration limits
  EXPECT_GT(clearance, 0.2);
}

TEST(TebPlanner, PassesAPillarWithClearance) {
  double clearance;
  const int cycles = Drive(Corridor(true), TebOptions{}, &clearance);
  ASSERT_GT(cycles, 0);
  EXPECT_GT(clearance, 0.05);
}

TEST(TebPlanner, PassesANarrowDoor) {
  double clearance;
  const int cycles = Drive(Corridor(false, true), TebOptions{}, &clearance);
  ASSERT_GT(cycles, 0);
  EXPECT_GT(clearance, 0.0);
}

TEST(TebPlanner, DifferentialDriveAlsoArrives) {
  TebOptions o;
  o.holonomic = false;
  double clearance;
  EXPECT_GT(Drive(Corridor(false), o, &clearance), 0);
  EXPECT_GT(clearance, 0.0);
}

TEST(TebPlanner, CommandsRespectTheLimits) {
  Costmap costmap;
  costmap.SetMap(Corridor(false));
  const DistanceField field(costmap.distance_field().data(), costmap.width(), costmap.height(),
                            costmap.resolution_m(), costmap.origin_x_m(), costmap.origin_y_m());
  TebPlanner teb;
  const TebResult r = teb.Plan({0.5, 1.0, 0.0}, {}, {{3.0, 1.0}, {5.5, 1.0}}, {5.5, 1.0, 0.0}, field);
  ASSERT_EQ(r.status, TebStatus::kOk);
  EXPECT_LE(std::hypot(r.cmd.vx, r.cmd.vy), 1.0 + 1e-9);
  EXPECT_LE(std::abs(r.cmd.wz), 3.1 + 1e-9);
  EXPECT_GE(teb.band().size(), 3u);
}

TEST(TebPlanner, RefusesToDriveIntoAnObstacle) {
  Costmap costmap;
  grid::GridMap m = Corridor(false);
  for (int y = 0; y < m.height; ++y)
    for (int x = 14; x < 18; ++x) m.cells[y * m.width + x] = 100;  // wall across at x = 0.75 m
  costmap.SetMap(m);
  const DistanceField field(costmap.distance_field().data(), costmap.width(), costmap.height(),
                            costmap.resolution_m(), costmap.origin_x_m(), costmap.origin_y_m());
  TebPlanner teb;
  const TebResult r = teb.Plan({0.5, 1.0, 0.0}, {}, {{5.5, 1.0}}, {5.5, 1.0, 0.0}, field);
  EXPECT_EQ(r.status, TebStatus::kCollisionAhead);
  EXPECT_EQ(r.cmd.vx, 0.0);
}

}  // namespace
}  // namespace explore::nav::teb
