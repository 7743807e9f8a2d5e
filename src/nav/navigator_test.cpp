#include "explore/nav/navigator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace explore::nav {
namespace {

// A 4 x 2 m room at 0.05 m with 0.1 m walls; optionally a closed box around (3, 1).
grid::GridMap Room(bool enclosed_goal) {
  grid::GridMap m;
  m.width = 80;
  m.height = 40;
  m.resolution_m = 0.05;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, 0);
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      const bool wall = x < 2 || y < 2 || x >= m.width - 2 || y >= m.height - 2;
      const bool box = enclosed_goal && x >= 52 && x <= 68 && y >= 12 && y <= 28 &&
                       (x <= 53 || x >= 67 || y <= 13 || y >= 27);
      if (wall || box) m.cells[static_cast<size_t>(y) * m.width + x] = 100;
    }
  }
  return m;
}

// Sets the cells [x0, x1) x [y0, y1) of m to value.
void Fill(grid::GridMap* m, int x0, int x1, int y0, int y1, int8_t value) {
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) m->cells[static_cast<size_t>(y) * m->width + x] = value;
  }
}

NavigatorOptions Options() {
  NavigatorOptions o;
  sim::FootprintOptions fp;
  ApplyFootprint(fp, &o);
  o.costmap.unknown_padding_m = 0.0;
  return o;
}

// Moves the robot by the navigator's commands at 10 Hz (a perfect base) until the goal ends or
// max_cycles have run (then the last, still active, result); bumped: the contact it reports.
CycleResult Drive(Navigator& nav, Pose2* robot, double* t, int max_cycles = 400,
                  bool bumped = false) {
  Twist2 velocity;
  CycleResult r;
  for (int i = 0; i < max_cycles; ++i) {
    r = nav.Cycle(*t, *robot, velocity, bumped);
    if (r.state != GoalState::kActive) return r;
    *robot = Compose(*robot, Pose2{0.1 * r.cmd.vx, 0.1 * r.cmd.vy, 0.1 * r.cmd.wz});
    velocity = r.cmd;
    *t += 0.1;
  }
  return r;
}

TEST(Navigator, FootprintCirclesCoverTheHullAndSetTheInscribedRadius) {
  sim::FootprintOptions fp;  // 0.16 x 0.12 m body, bumpers at +-0.11 m, 0.18 m wide: 0.22 x 0.18
  NavigatorOptions o;
  ApplyFootprint(fp, &o);
  EXPECT_DOUBLE_EQ(o.teb.footprint_circle_offset_m, 0.055);
  EXPECT_DOUBLE_EQ(o.teb.footprint_circle_radius_m, std::hypot(0.055, 0.09));  // 0.1055 m
  EXPECT_DOUBLE_EQ(o.costmap.inscribed_radius_m, o.teb.footprint_circle_radius_m);
  // Every hull corner and side midpoint lies in one of the circles at x = +-0.055.
  for (double x : {-0.11, 0.0, 0.11}) {
    for (double y : {-0.09, 0.0, 0.09}) {
      const double d = std::min(std::hypot(x - 0.055, y), std::hypot(x + 0.055, y));
      EXPECT_LE(d, o.teb.footprint_circle_radius_m + 1e-12) << x << ", " << y;
    }
  }
}

TEST(Navigator, ReachesAGoalAndGoesIdle) {
  Navigator nav(Options());
  nav.SetMap(Room(false));
  Pose2 robot{0.5, 1.0, 0.0};
  double t = 0.0;
  nav.SetGoal({3.3, 1.4, 0.0}, t);
  EXPECT_TRUE(nav.active());
  const CycleResult r = Drive(nav, &robot, &t);
  EXPECT_EQ(r.state, GoalState::kSucceeded) << r.message;
  EXPECT_NEAR(robot.x, 3.3, 0.2);
  EXPECT_NEAR(robot.y, 1.4, 0.2);
  EXPECT_FALSE(nav.active());
  EXPECT_EQ(nav.Cycle(t, robot, {}, false).state, GoalState::kIdle);
}

TEST(Navigator, AGoalAMapShowsExploredSucceedsEarly) {
  // Unknown from x = 3.5 m on: frontier cells at x = 3.45-3.5 m, 3 cells from the goal's cell.
  grid::GridMap partial = Room(false);
  Fill(&partial, 70, partial.width - 2, 2, partial.height - 2, grid::GridMap::kUnknown);
  NavigatorOptions o = Options();
  o.explored_goal_radius_m = 0.4;
  Navigator nav(o);
  nav.SetMap(Room(false));
  Pose2 robot{0.5, 1.0, 0.0};
  double t = 0.0;
  nav.SetGoal({3.3, 1.4, 0.0}, t);
  // The map from before the goal is not checked, and one with a frontier 0.15 m from the goal
  // does not end it.
  EXPECT_EQ(Drive(nav, &robot, &t, 10).state, GoalState::kActive);
  nav.SetMap(partial);
  EXPECT_EQ(Drive(nav, &robot, &t, 10).state, GoalState::kActive);
  // The next map shows none: the goal ends at once, metres short of it.
  nav.SetMap(Room(false));
  const CycleResult r = nav.Cycle(t, robot, {}, false);
  EXPECT_EQ(r.state, GoalState::kSucceeded);
  EXPECT_EQ(r.message, "target explored");
  EXPECT_GT(std::hypot(3.3 - robot.x, 1.4 - robot.y), 1.0);
  EXPECT_FALSE(nav.active());

  // A radius short of the frontier: the partial map ends the goal too.
  o.explored_goal_radius_m = 0.1;
  Navigator near(o);
  near.SetMap(Room(false));
  robot = {0.5, 1.0, 0.0};
  near.SetGoal({3.3, 1.4, 0.0}, t);
  EXPECT_EQ(Drive(near, &robot, &t, 10).state, GoalState::kActive);
  near.SetMap(partial);
  EXPECT_EQ(near.Cycle(t, robot, {}, false).message, "target explored");
}

TEST(Navigator, TypedAborts) {
  {  // A goal inside a closed box, beyond the goal tolerance: no path.
    NavigatorOptions o = Options();
    o.astar.goal_tolerance_m = 0.1;
    Navigator nav(o);
    nav.SetMap(Room(true));
    nav.SetGoal({3.0, 1.0, 0.0}, 0.0);
    const CycleResult r = nav.Cycle(0.0, {0.5, 1.0, 0.0}, {}, false);
    EXPECT_EQ(r.state, GoalState::kAborted);
    EXPECT_EQ(r.message, "no_path");
  }
  {  // Bumper contact.
    Navigator nav(Options());
    nav.SetMap(Room(false));
    nav.SetGoal({3.0, 1.0, 0.0}, 0.0);
    EXPECT_EQ(nav.Cycle(0.0, {0.5, 1.0, 0.0}, {}, false).state, GoalState::kActive);
    EXPECT_EQ(nav.Cycle(0.1, {0.5, 1.0, 0.0}, {}, true).message, "collision");
  }
  {  // A robot that does not move: stuck after stuck_timeout_s; timed_out first if shorter.
    NavigatorOptions o = Options();
    o.stuck_timeout_s = 2.0;
    Navigator nav(o);
    nav.SetMap(Room(false));
    nav.SetGoal({3.0, 1.0, 0.0}, 0.0);
    CycleResult r;
    for (double t = 0.0; t < 5.0 && (r.state == GoalState::kActive || t == 0.0); t += 0.1) {
      r = nav.Cycle(t, {0.5, 1.0, 0.0}, {}, false);
    }
    EXPECT_EQ(r.message, "stuck");
    o.goal_timeout_s = 1.0;
    Navigator timed(o);
    timed.SetMap(Room(false));
    timed.SetGoal({3.0, 1.0, 0.0}, 0.0);
    EXPECT_EQ(timed.Cycle(1.5, {0.5, 1.0, 0.0}, {}, false).message, "timed_out");
  }
  {  // A robot that goes back and forth by 0.2 m: oscillation, once stuck is out of the way.
    NavigatorOptions o = Options();
    o.stuck_timeout_s = 100.0;
    o.oscillation_timeout_s = 2.0;
    o.oscillation_distance_m = 0.5;
    Navigator nav(o);
    nav.SetMap(Room(false));
    nav.SetGoal({3.0, 1.0, 0.0}, 0.0);
    CycleResult r;
    double t = 0.0;
    for (int i = 0; i < 50 && (r.state == GoalState::kActive || i == 0); ++i, t += 0.1) {
      r = nav.Cycle(t, {i % 2 ? 0.7 : 0.5, 1.0, 0.0}, {}, false);
    }
    EXPECT_EQ(r.message, "oscillation");
    EXPECT_NEAR(t, 2.2, 0.15);  // the first cycle past oscillation_timeout_s
  }
}

TEST(Navigator, DrivingFarMoreThanTheFirstPlanIsADetour) {
  // The first plan is 2.5 m; the robot then sweeps 1 m back and forth (so neither stuck nor
  // oscillation ends it): detour once it has driven 2 x 2.5 + 1 m.
  NavigatorOptions o = Options();
  o.stuck_timeout_s = 100.0;
  o.oscillation_timeout_s = 0.0;
  o.detour_factor = 2.0;
  o.detour_slack_m = 1.0;
  Navigator nav(o);
  nav.SetMap(Room(false));
  nav.SetGoal({3.0, 1.0, 0.0}, 0.0);
  CycleResult r;
  double driven = 0.0;
  for (int i = 0; i < 100 && (r.state == GoalState::kActive || i == 0); ++i) {
    r = nav.Cycle(0.1 * i, {i % 2 ? 1.5 : 0.5, 1.0, 0.0}, {}, false);
    if (r.state == GoalState::kActive && i > 0) driven += 1.0;
  }
  EXPECT_EQ(r.message, "detour");
  EXPECT_DOUBLE_EQ(driven, 6.0);  // 6 m did not abort, the 7th metre did
  o.detour_factor = 0.0;  // off: the same sweep goes on
  Navigator off(o);
  off.SetMap(Room(false));
  off.SetGoal({3.0, 1.0, 0.0}, 0.0);
  for (int i = 0; i < 100; ++i) r = off.Cycle(0.1 * i, {i % 2 ? 1.5 : 0.5, 1.0, 0.0}, {}, false);
  EXPECT_EQ(r.state, GoalState::kActive) << r.message;
}

TEST(Navigator, ALongerPlanAfterAMapChangeIsNotALackOfProgress) {
  // A wall grows across the way (as walls appear while planning through unknown space): the
  // detour is 1.5 m longer, more than the robot can make up within stuck_timeout_s, yet it
  // drives on and arrives, because progress is measured along the current plan.
  NavigatorOptions o = Options();
  o.stuck_timeout_s = 1.0;
  Navigator nav(o);
  nav.SetMap(Room(false));
  Pose2 robot{0.5, 0.6, 0.0};
  double t = 0.0;
  nav.SetGoal({3.3, 0.6, 0.0}, t);
  const CycleResult first = Drive(nav, &robot, &t, 10);  // 1 s towards the goal
  ASSERT_EQ(first.state, GoalState::kActive) << first.message;
  grid::GridMap walled = Room(false);
  Fill(&walled, 40, 42, 0, 30, 100);  // x = 2.0 .. 2.1 m, from the bottom wall up to y = 1.5 m
  nav.SetMap(walled);
  const CycleResult r = Drive(nav, &robot, &t);
  EXPECT_EQ(r.state, GoalState::kSucceeded) << r.message;
}

TEST(Navigator, ARobotAgainstAWallBacksAwayAndGoesOn) {
  // The last goal ended in contact: the hull overlaps the bottom wall (its edge at y = 0.1 m)
  // and the bumper still reads contact. The new goal is not a collision: the robot gets off the
  // wall and drives to the goal.
  Navigator nav(Options());
  nav.SetMap(Room(false));
  Pose2 robot{1.0, 0.15, 0.0};
  double t = 0.0;
  nav.SetGoal({3.0, 1.0, 0.0}, t);
  const CycleResult off = Drive(nav, &robot, &t, 3, /*bumped=*/true);  // still in contact
  ASSERT_EQ(off.state, GoalState::kActive) << off.message;
  EXPECT_GT(robot.y, 0.15);
  const CycleResult r = Drive(nav, &robot, &t);
  EXPECT_EQ(r.state, GoalState::kSucceeded) << r.message;
  // Contact after it has cleared is a collision.
  nav.SetGoal({0.5, 1.0, 0.0}, t);
  EXPECT_EQ(nav.Cycle(t, robot, {}, false).state, GoalState::kActive);
  EXPECT_EQ(nav.Cycle(t + 0.1, robot, {}, true).message, "collision");
}

TEST(Navigator, AfterACollisionTheNextGoalFirstBacksOff) {
  // A goal ends in a collision while driving: at rest against the obstacle the bumper reads
  // nothing, so the next goal first reverses the command that hit, at escape_speed_mps for
  // bump_backoff_m, and contact meanwhile is the old one.
  Navigator nav(Options());
  nav.SetMap(Room(false));
  const Pose2 robot{0.5, 1.0, 0.0};
  nav.SetGoal({3.3, 1.0, 0.0}, 0.0);
  Twist2 hit;
  double t = 0.0;
  for (; t < 0.45; t += 0.1) hit = nav.Cycle(t, robot, {}, false).cmd;
  ASSERT_GT(std::hypot(hit.vx, hit.vy), 1e-3);
  ASSERT_EQ(nav.Cycle(t, robot, {}, true).message, "collision");
  nav.SetGoal({0.5, 1.5, 0.0}, t);
  const double speed = std::hypot(hit.vx, hit.vy);
  for (int i = 0; i < 10; ++i, t += 0.1) {  // 0.1 m at 0.1 m/s: 1 s
    const CycleResult r = nav.Cycle(t, robot, {}, i == 2);
    ASSERT_EQ(r.state, GoalState::kActive) << r.message;
    EXPECT_NEAR(r.cmd.vx, -0.1 * hit.vx / speed, 1e-9);
    EXPECT_NEAR(r.cmd.vy, -0.1 * hit.vy / speed, 1e-9);
    EXPECT_EQ(r.cmd.wz, 0.0);
  }
  // Then it drives on: the command no longer is the back-off.
  const CycleResult on = nav.Cycle(t + 0.05, robot, {}, false);
  EXPECT_EQ(on.state, GoalState::kActive);
  EXPECT_GT(on.cmd.vy, 0.0);
}

TEST(Navigator, AMarkThatSealsTheOnlyPassageIsForgotten) {
  // The room split at x = 2.0-2.1 m by a wall with a 0.3 m gap at y = 0.85-1.15 m: wide enough
  // for the hull's circles (2 x 0.106 m), too narrow to pass a mark inflated by that radius.
  grid::GridMap m = Room(false);
  Fill(&m, 40, 42, 0, 17, 100);
  Fill(&m, 40, 42, 23, 40, 100);
  Navigator nav(Options());
  nav.SetMap(m);
  const Pose2 robot{1.95, 1.0, 0.0};
  nav.SetGoal({3.3, 1.0, 0.0}, 0.0);
  double t = 0.0;
  for (; t < 0.45; t += 0.1) {
    ASSERT_EQ(nav.Cycle(t, robot, {}, false).state, GoalState::kActive);
  }
  ASSERT_EQ(nav.Cycle(t, robot, {}, true).message, "collision");
  int cx, cy;
  nav.costmap().WorldToCell(2.05, 1.0, &cx, &cy);
  ASSERT_FALSE(nav.costmap().Traversable(cx, cy));  // the gap is sealed
  // The next goal through the gap plans without the mark instead of failing with no_path.
  nav.SetGoal({3.3, 1.0, 0.0}, t);
  for (int i = 0; i <= 12; ++i) {
    const CycleResult r = nav.Cycle(t + 0.1 * i, robot, {}, false);
    ASSERT_EQ(r.state, GoalState::kActive) << r.message;
  }
  EXPECT_TRUE(nav.costmap().Traversable(cx, cy));
  bool through_gap = false;
  for (const Eigen::Vector2d& p : nav.global_path()) {
    through_gap = through_gap || (p.x() > 2.0 && p.x() < 2.1 && std::abs(p.y() - 1.0) < 0.15);
  }
  EXPECT_TRUE(through_gap);
}

TEST(Navigator, ACollisionMarksWhereTheHullTouchedForAWhile) {
  NavigatorOptions o = Options();
  o.contact_memory_s = 5.0;
  Navigator nav(o);
  nav.SetMap(Room(false));
  const Pose2 robot{0.5, 1.0, 0.3};
  nav.SetGoal({3.3, 1.0, 0.0}, 0.0);
  Twist2 hit;
  double t = 0.0;
  for (; t < 0.45; t += 0.1) hit = nav.Cycle(t, robot, {}, false).cmd;
  const double speed = std::hypot(hit.vx, hit.vy);
  ASSERT_GT(speed, 1e-3);
  // The inscribed radius ahead along the command, rotated by the heading into the map frame.
  const double k = o.costmap.inscribed_radius_m / speed;
  const double c = std::cos(robot.yaw), s = std::sin(robot.yaw);
  const Eigen::Vector2d mark(0.5 + k * (c * hit.vx - s * hit.vy),
                             1.0 + k * (s * hit.vx + c * hit.vy));
  auto marked = [&] {
    int cx, cy;
    nav.costmap().WorldToCell(mark.x(), mark.y(), &cx, &cy);
    return nav.costmap().cost(cx, cy) == Costmap::kLethal;
  };
  EXPECT_FALSE(marked());
  ASSERT_EQ(nav.Cycle(t, robot, {}, true).message, "collision");
  EXPECT_TRUE(marked());
  // The next plan there (after the 1 s back-off) keeps the robot's centre off the mark by the
  // inscribed radius.
  nav.SetGoal({3.3, 1.0, 0.0}, t);
  for (int i = 0; i <= 12; ++i) {
    ASSERT_EQ(nav.Cycle(t + 0.1 * i, robot, {}, false).state, GoalState::kActive);
  }
  ASSERT_FALSE(nav.global_path().empty());
  for (const Eigen::Vector2d& p : nav.global_path()) {
    EXPECT_GE((p - mark).norm(), o.costmap.inscribed_radius_m) << p.transpose();
  }
  EXPECT_TRUE(marked());
  EXPECT_EQ(nav.Cycle(t + 5.05, robot, {}, false).state, GoalState::kActive);
  EXPECT_FALSE(marked());  // expired
  // A reset forgets a mark at once (this one lies along the latest command); contact_memory_s
  // 0 makes none.
  auto lethal = [&] {
    int n = 0;
    for (int y = 0; y < nav.costmap().height(); ++y) {
      for (int x = 0; x < nav.costmap().width(); ++x) {
        n += nav.costmap().cost(x, y) == Costmap::kLethal;
      }
    }
    return n;
  };
  const int walls = lethal();
  ASSERT_EQ(nav.Cycle(t + 5.1, robot, {}, true).message, "collision");
  EXPECT_GT(lethal(), walls);
  nav.ForgetContacts();
  EXPECT_EQ(lethal(), walls);
  o.contact_memory_s = 0.0;
  Navigator off(o);
  off.SetMap(Room(false));
  off.SetGoal({3.3, 1.0, 0.0}, 0.0);
  for (t = 0.0; t < 0.45; t += 0.1) off.Cycle(t, robot, {}, false);
  ASSERT_EQ(off.Cycle(t, robot, {}, true).message, "collision");
  int cx, cy;
  off.costmap().WorldToCell(mark.x(), mark.y(), &cx, &cy);
  EXPECT_NE(off.costmap().cost(cx, cy), Costmap::kLethal);
}

TEST(Navigator, EscapeCommandPointsAwayFromTheNearestObstacle) {
  Costmap c(Options().costmap);
  c.SetMap(Room(false));  // the bottom wall's cells at y = 0 .. 0.1 m
  const teb::DistanceField field(c.distance_field().data(), c.width(), c.height(),
                                 c.resolution_m(), c.origin_x_m(), c.origin_y_m());
  // Facing +x: away from the wall is the robot's +y.
  Twist2 v = EscapeCommand({2.0, 0.2, 0.0}, field, 0.1, true);
  EXPECT_NEAR(v.vx, 0.0, 1e-6);
  EXPECT_NEAR(v.vy, 0.1, 1e-6);
  // Facing +y: straight ahead.
  v = EscapeCommand({2.0, 0.2, M_PI / 2}, field, 0.1, true);
  EXPECT_NEAR(v.vx, 0.1, 1e-6);
  EXPECT_NEAR(v.vy, 0.0, 1e-6);
  // A differential drive facing 45 degrees up and right: along its heading only.
  v = EscapeCommand({2.0, 0.2, M_PI / 4}, field, 0.1, false);
  EXPECT_NEAR(v.vx, 0.1 * std::sqrt(0.5), 1e-6);
  EXPECT_EQ(v.vy, 0.0);
}

TEST(Navigator, PlansToAGoalPastTheMapThroughUnknownSpace) {
  // A 4 x 2 m map of free space only (a SLAM map that has seen just this): a goal 2 m past
  // its right edge is planned through the unknown cells the costmap grows to; one farther than
  // goal_beyond_map_m is out of the map.
  grid::GridMap m = Room(false);
  for (int y = 2; y < m.height - 2; ++y) m.cells[static_cast<size_t>(y) * m.width + m.width - 1] = -1;
  for (int y = 2; y < m.height - 2; ++y) m.cells[static_cast<size_t>(y) * m.width + m.width - 2] = -1;
  NavigatorOptions o = Options();
  o.goal_beyond_map_m = 5.0;
  Navigator nav(o);
  nav.SetMap(m);
  nav.SetGoal({6.0, 1.0, 0.0}, 0.0);
  const CycleResult r = nav.Cycle(0.0, {0.5, 1.0, 0.0}, {}, false);
  EXPECT_EQ(r.state, GoalState::kActive) << r.message;
  ASSERT_FALSE(nav.global_path().empty());
  EXPECT_NEAR(nav.global_path().back().x(), 6.0, 0.05);
  EXPECT_GT(nav.costmap().width(), m.width);  // grown to the goal
  nav.SetGoal({12.0, 1.0, 0.0}, 0.0);
  EXPECT_EQ(nav.Cycle(0.0, {0.5, 1.0, 0.0}, {}, false).message, "goal_out_of_map");
}

TEST(Navigator, ScanEndpointsKeepValidReturnsInTheMapFrame) {
  const std::vector<float> ranges{1.0f, std::numeric_limits<float>::infinity(), 0.05f, 2.0f};
  // Laser at (1, 2) facing +y; beams at 0, 90, 180, 270 degrees.
  const auto points = ScanEndpoints({1.0, 2.0, M_PI / 2}, ranges, 0.0, M_PI / 2, 0.1, 10.0);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_NEAR(points[0].x(), 1.0, 1e-12);
  EXPECT_NEAR(points[0].y(), 3.0, 1e-12);
  EXPECT_NEAR(points[1].x(), 3.0, 1e-12);  // 270 degrees of the laser = +x of the map
  EXPECT_NEAR(points[1].y(), 2.0, 1e-12);
}

}  // namespace
}  // namespace explore::nav
