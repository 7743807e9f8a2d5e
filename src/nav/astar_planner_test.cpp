#include "explore/nav/astar_planner.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <queue>
#include <random>
#include <stdexcept>

namespace explore::nav {
namespace {

// Rows given top first; '#' wall, '.' free, '?' unknown.
grid::GridMap FromRows(const std::vector<std::string>& rows) {
  grid::GridMap m;
  m.height = static_cast<int>(rows.size());
  m.width = static_cast<int>(rows[0].size());
  m.resolution_m = 1.0;
  m.cells.resize(static_cast<size_t>(m.width) * m.height);
  for (int r = 0; r < m.height; ++r) {
    for (int c = 0; c < m.width; ++c) {
      const char ch = rows[r][c];
      m.cells[static_cast<size_t>(m.height - 1 - r) * m.width + c] =
          ch == '#' ? 100 : ch == '?' ? -1 : 0;
    }
  }
  return m;
}

// Costmap without inflation: costs are exactly 0 (free) or lethal.
CostmapOptions Bare() {
  CostmapOptions o;
  o.inscribed_radius_m = 0.0;
  o.inflation_radius_m = 0.0;
  return o;
}

// Dijkstra with the same step costs and corner rule, as the reference.
double Dijkstra(const Costmap& c, Eigen::Vector2i s, Eigen::Vector2i g, double cost_factor) {
  const int w = c.width(), h = c.height();
  std::vector<double> dist(static_cast<size_t>(w) * h, 1e18);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> pq;
  dist[s.y() * w + s.x()] = 0;
  pq.emplace(0.0, s.y() * w + s.x());
  while (!pq.empty()) {
    auto [d, i] = pq.top();
    pq.pop();
    if (d > dist[i]) continue;
    const int x = i % w, y = i / w;
    if (x == g.x() && y == g.y()) return d;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        if (!c.Traversable(x + dx, y + dy)) continue;
        if (dx && dy && (!c.Traversable(x + dx, y) || !c.Traversable(x, y + dy))) continue;
        const double step = (dx && dy ? std::sqrt(2.0) : 1.0) *
                            (1.0 + cost_factor * std::min<int>(c.cost(x + dx, y + dy), 252) / 252.0);
        const int j = (y + dy) * w + x + dx;
        if (d + step < dist[j]) {
          dist[j] = d + step;
          pq.emplace(dist[j], j);
        }
      }
    }
  }
  return -1.0;
}

TEST(AStar, ExactCostOnAHandBuiltGrid) {
  Costmap c(Bare());
  c.SetMap(FromRows({
      ".....",
      ".###.",
      ".....",
  }));
  AStarPlanner planner;
  const PlanResult r = planner.PlanCells(c, {0, 1}, {4, 1});  // around the wall
  ASSERT_TRUE(r.ok()) << ToString(r.status);
  // Up one, four across, down one: the diagonals past the wall's ends would cut its corners.
  EXPECT_NEAR(r.cost, 6.0, 1e-6);
  EXPECT_EQ(r.cells.size(), 7u);
  EXPECT_EQ(r.cells.front(), Eigen::Vector2i(0, 1));
  EXPECT_EQ(r.cells.back(), Eigen::Vector2i(4, 1));
}

TEST(AStar, NoCornerCutting) {
  Costmap c(Bare());
  c.SetMap(FromRows({
      ".#",
      "#.",
  }));
  AStarPlanner planner;
  EXPECT_EQ(planner.PlanCells(c, {0, 1}, {1, 0}).status, PlanStatus::kNoPath);
}

TEST(AStar, TypedOutcomes) {
  Costmap c(Bare());
  c.SetMap(FromRows({
      "....#...",
      "....#.#.",
      "....#.##",
  }));
  AStarOptions o;
  o.start_escape_radius_m = 1.5;  // cells are 1 m here
  o.goal_tolerance_m = 1.5;
  AStarPlanner planner(o);
  EXPECT_EQ(planner.PlanCells(c, {-1, 0}, {1, 1}).status, PlanStatus::kStartOutOfMap);
  EXPECT_EQ(planner.PlanCells(c, {0, 0}, {9, 1}).status, PlanStatus::kGoalOutOfMap);
  EXPECT_EQ(planner.PlanCells(c, {0, 0}, {5, 0}).status, PlanStatus::kNoPath);
  // Start inside the wall escapes to the nearest free cell.
  const PlanResult escaped = planner.PlanCells(c, {4, 1}, {0, 0});
  EXPECT_TRUE(escaped.ok());
  EXPECT_TRUE(escaped.start_moved);
  // A goal in the wall moves to the nearest reachable cell: from the right-hand room that is
  // (5, 1), although (3, 1) on the far side of the wall is as near.
  const PlanResult moved = planner.PlanCells(c, {5, 0}, {4, 1});
  ASSERT_TRUE(moved.ok()) << ToString(moved.status);
  EXPECT_TRUE(moved.goal_moved);
  EXPECT_EQ(moved.cells.back(), Eigen::Vector2i(5, 1));
  // An enclosed goal with nothing reachable nearby.
  AStarOptions tight;
  tight.goal_tolerance_m = 0.5;
  AStarPlanner strict(tight);
  EXPECT_EQ(strict.PlanCells(c, {0, 0}, {7, 0}).status, PlanStatus::kGoalBlocked);
  // Budget exhausted.
  AStarOptions tiny;
  tiny.max_expansions = 1;
  c.SetMap(FromRows({std::string(200, '.'), std::string(200, '.'), std::string(200, '.'),
                     std::string(200, '.'), std::string(200, '.'), std::string(200, '.'),
                     std::string(200, '.'), std::string(200, '.'), std::string(200, '.'),
                     std::string(200, '.'), std::string(200, '.'), std::string(200, '.'),
                     std::string(200, '.'), std::string(200, '.'), std::string(200, '.'),
                     std::string(200, '.'), std::string(200, '.'), std::string(200, '.'),
                     std::string(200, '.'), std::string(200, '.'), std::string(200, '.'),
                     std::string(200, '.'), std::string(200, '.'), std::string(200, '.')}));
  AStarPlanner limited(tiny);
  EXPECT_EQ(limited.PlanCells(c, {0, 0}, {199, 23}).status, PlanStatus::kTimedOut);
}

TEST(AStar, GoalsAtAWallMoveOffItInSight) {
  CostmapOptions wide = Bare();
  wide.inflation_radius_m = 3.0;  // the distance field reaches this far (then it is capped)
  Costmap c(wide);
  // 1 m cells; the wall is column 3, the right-hand room behind it.
  c.SetMap(FromRows({
      "...#...",
      "...#...",
      "...#...",
      "...#...",
      "...#...",
  }));
  AStarOptions o;
  o.goal_tolerance_m = 2.5;
  o.goal_clearance_m = 2.0;  // distance to the wall's cells
  o.goal_clearance_radius_m = 2.5;
  AStarPlanner planner(o);
  // (2, 2) is 1 m from the wall: it moves to (1, 2), 2 m from it, in sight, and not to the
  // equally near (5, 2) behind the wall.
  const PlanResult moved = planner.PlanCells(c, {0, 0}, {2, 2});
  ASSERT_TRUE(moved.ok()) << ToString(moved.status);
  EXPECT_TRUE(moved.goal_moved);
  EXPECT_EQ(moved.cells.back(), Eigen::Vector2i(1, 2));
  // A clear goal stays.
  const PlanResult kept = planner.PlanCells(c, {0, 0}, {1, 4});
  ASSERT_TRUE(kept.ok());
  EXPECT_FALSE(kept.goal_moved);
  EXPECT_EQ(kept.cells.back(), Eigen::Vector2i(1, 4));
  // Nothing clear enough within the tolerance: the goal itself, unmoved.
  AStarOptions strict = o;
  strict.goal_clearance_m = 5.0;
  AStarPlanner planner5(strict);
  const PlanResult unmoved = planner5.PlanCells(c, {0, 0}, {2, 2});
  ASSERT_TRUE(unmoved.ok());
  EXPECT_FALSE(unmoved.goal_moved);
  EXPECT_EQ(unmoved.cells.back(), Eigen::Vector2i(2, 2));
  // A free goal behind the wall that only lacks clearance has no path (it is not blocked).
  EXPECT_EQ(planner.PlanCells(c, {0, 0}, {4, 2}).status, PlanStatus::kNoPath);
  // A free goal moves no farther than goal_clearance_radius_m: (1, 2) is 1 m away.
  AStarOptions near = o;
  near.goal_clearance_radius_m = 0.5;
  const PlanResult stays = AStarPlanner(near).PlanCells(c, {0, 0}, {2, 2});
  ASSERT_TRUE(stays.ok());
  EXPECT_FALSE(stays.goal_moved);
  EXPECT_EQ(stays.cells.back(), Eigen::Vector2i(2, 2));
}

TEST(AStar, UnknownSpaceIsPlannedThroughWhenAllowed) {
  const grid::GridMap m = FromRows({"..???.."});
  CostmapOptions o = Bare();
  o.unknown_cost = 0;
  Costmap through(o);
  through.SetMap(m);
  AStarPlanner planner;
  EXPECT_TRUE(planner.PlanCells(through, {0, 0}, {6, 0}).ok());
  o.unknown_is_traversable = false;
  Costmap blocked(o);
  blocked.SetMap(m);
  EXPECT_EQ(planner.PlanCells(blocked, {0, 0}, {6, 0}).status, PlanStatus::kNoPath);
}

TEST(BucketQueue, LowestBucketFirstLastInFirstOutWithin) {
  BucketQueue<int> q;
  q.Reset(10.0, 0.5, 4.0);
  q.push(11.2, 1);  // bucket 2
  q.push(10.1, 2);  // bucket 0
  q.push(10.4, 3);  // bucket 0
  q.push(13.9, 4);  // bucket 7
  int64_t b;
  EXPECT_EQ(q.pop(&b), 3);
  EXPECT_EQ(b, 0);
  EXPECT_EQ(q.pop(&b), 2);
  EXPECT_EQ(q.pop(&b), 1);
  EXPECT_EQ(b, 2);
  q.push(10.2, 5);  // below the current bucket (rounding): goes into it
  EXPECT_EQ(q.pop(&b), 5);
  EXPECT_EQ(b, 2);
  EXPECT_EQ(q.pop(&b), 4);
  EXPECT_EQ(b, 7);
  EXPECT_TRUE(q.empty());
}

TEST(AStar, CostEqualsDijkstraOnRandomGrids) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    grid::GridMap m;
    m.width = 40 + trial;
    m.height = 30;
    m.resolution_m = 0.05;
    m.cells.resize(static_cast<size_t>(m.width) * m.height);
    for (auto& v : m.cells) v = (rng() % 100) < 22 ? 100 : 0;
    m.cells[0] = 0;
    m.cells.back() = 0;
    CostmapOptions o;
    o.inscribed_radius_m = trial % 2 ? 0.0 : 0.04;
    o.inflation_radius_m = trial % 3 ? 0.0 : 0.2;
    Costmap c(o);
    c.SetMap(m);
    AStarPlanner planner;
    const Eigen::Vector2i s(0, 0), g(m.width - 1, m.height - 1);
    if (!c.Traversable(0, 0) || !c.Traversable(g.x(), g.y())) continue;
    const PlanResult r = planner.PlanCells(c, s, g);
    const double ref = Dijkstra(c, s, g, planner.options().cost_factor);
    if (ref < 0) {
      EXPECT_EQ(r.status, PlanStatus::kNoPath) << trial;
    } else {
      ASSERT_TRUE(r.ok()) << trial;
      EXPECT_NEAR(r.cost, ref, 1e-9 * ref) << trial;  // exact up to summation order
    }
  }
}

// Cost of a cell path under the planner's step costs; -1 when a step is not a legal move.
double PathCost(const Costmap& c, const std::vector<Eigen::Vector2i>& cells, double cost_factor) {
  double total = 0.0;
  for (size_t k = 1; k < cells.size(); ++k) {
    const Eigen::Vector2i a = cells[k - 1], d = cells[k] - a;
    if (d.cwiseAbs().maxCoeff() != 1 || !c.Traversable(cells[k].x(), cells[k].y())) return -1.0;
    if (d.x() && d.y() && (!c.Traversable(a.x() + d.x(), a.y()) ||
                           !c.Traversable(a.x(), a.y() + d.y()))) {
      return -1.0;
    }
    total += (d.x() && d.y() ? std::sqrt(2.0) : 1.0) *
             (1.0 + cost_factor * std::min<int>(c.cost(cells[k].x(), cells[k].y()), 252) / 252.0);
  }
  return total;
}

// Dijkstra's cost on maps that mix open space, walls with gaps and inflation costs, from random
// starts to random goals, with cost factors 0, 3 and 20, and the path returned is a legal one of
// that cost.
TEST(AStar, OptimalBetweenRandomCellsOfInflatedMaps) {
  std::mt19937 rng(5);
  int solved = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    grid::GridMap m;
    m.width = 8 + static_cast<int>(rng() % 40);
    m.height = 8 + static_cast<int>(rng() % 40);
    m.resolution_m = 0.05;
    m.cells.assign(static_cast<size_t>(m.width) * m.height, 0);
    const int density = static_cast<int>(rng() % 35);
    for (auto& v : m.cells) v = static_cast<int>(rng() % 100) < density ? 100 : 0;
    // A few walls with gaps, so some maps have long open runs and corners.
    for (int w = static_cast<int>(rng() % 3); w > 0; --w) {
      const int x = static_cast<int>(rng() % m.width);
      for (int y = 0; y < m.height; ++y) {
        if (rng() % 6) m.cells[static_cast<size_t>(y) * m.width + x] = 100;
      }
    }
    CostmapOptions o;
    o.inscribed_radius_m = trial % 2 ? 0.0 : 0.04;
    o.inflation_radius_m = std::array<double, 3>{0.0, 0.1, 0.25}[trial % 3];
    Costmap c(o);
    c.SetMap(m);
    const Eigen::Vector2i s(static_cast<int>(rng() % m.width), static_cast<int>(rng() % m.height));
    const Eigen::Vector2i g(static_cast<int>(rng() % m.width), static_cast<int>(rng() % m.height));
    if (!c.Traversable(s.x(), s.y()) || !c.Traversable(g.x(), g.y())) continue;
    // Steep cost factors too: the pruning of moves the parent relaxed holds for any >= 0.
    AStarOptions options;
    options.cost_factor = std::array<double, 3>{0.0, 3.0, 20.0}[(trial / 3) % 3];
    const double factor = options.cost_factor;
    const double ref = Dijkstra(c, s, g, factor);
    AStarPlanner planner(options);
    const PlanResult r = planner.PlanCells(c, s, g);
    if (ref < 0) {
      EXPECT_EQ(r.status, PlanStatus::kNoPath) << trial;
      continue;
    }
    ASSERT_TRUE(r.ok()) << trial;
    ++solved;
    EXPECT_NEAR(r.cost, ref, 1e-9 * (1.0 + ref)) << trial;
    ASSERT_EQ(r.cells.front(), s) << trial;
    ASSERT_EQ(r.cells.back(), g) << trial;
    EXPECT_NEAR(PathCost(c, r.cells, factor), ref, 1e-9 * (1.0 + ref)) << trial;
  }
  EXPECT_GT(solved, 250);
}

// Dijkstra's cost from one cell to every cell, +inf where the reference finds no path; a
// blocked start escapes to a free cell near it, and one with none leaves everything +inf.
TEST(AStar, CostsFromEqualDijkstraToEveryCell) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    grid::GridMap m;
    m.width = 12 + static_cast<int>(rng() % 20);
    m.height = 10 + static_cast<int>(rng() % 20);
    m.resolution_m = 0.05;
    m.cells.resize(static_cast<size_t>(m.width) * m.height);
    for (auto& v : m.cells) v = (rng() % 100) < 25 ? 100 : 0;
    CostmapOptions o;
    o.inflation_radius_m = trial % 2 ? 0.0 : 0.2;
    o.inscribed_radius_m = 0.0;
    Costmap c(o);
    c.SetMap(m);
    const Eigen::Vector2i s(static_cast<int>(rng() % m.width), static_cast<int>(rng() % m.height));
    if (!c.Traversable(s.x(), s.y())) continue;
    AStarOptions options;
    options.cost_factor = trial % 3 ? 3.0 : 0.0;
    AStarPlanner planner(options);
    const std::vector<float> costs = planner.CostsFrom(c, s);
    ASSERT_EQ(costs.size(), m.cells.size());
    for (int y = 0; y < m.height; ++y) {
      for (int x = 0; x < m.width; ++x) {
        const double ref = s == Eigen::Vector2i(x, y) ? 0.0
                           : c.Traversable(x, y)
                               ? Dijkstra(c, s, {x, y}, options.cost_factor)
                               : -1.0;
        const float got = costs[static_cast<size_t>(y) * m.width + x];
        if (ref < 0) {
          EXPECT_TRUE(std::isinf(got)) << trial << " " << x << "," << y;
        } else {
          EXPECT_NEAR(got, ref, 1e-5 * (1.0 + ref)) << trial << " " << x << "," << y;
        }
      }
    }
  }
  // A start in a wall escapes to the nearest free cell (the first of equals by index: the one
  // below); with no free cell near, everything stays +inf.
  Costmap c(Bare());
  c.SetMap(FromRows({"....", "#...", "....", "...."}));  // the '#' is cell (0, 2)
  AStarOptions options;
  options.start_escape_radius_m = 1.0;
  AStarPlanner planner(options);
  const std::vector<float> costs = planner.CostsFrom(c, {0, 2});
  EXPECT_FLOAT_EQ(costs[1 * 4 + 0], 0.0f);
  EXPECT_FLOAT_EQ(costs[1 * 4 + 1], 1.0f);
  EXPECT_TRUE(std::isinf(costs[2 * 4 + 0]));
  Costmap walls(Bare());
  walls.SetMap(FromRows({"####", "####"}));
  for (float v : planner.CostsFrom(walls, {1, 1})) EXPECT_TRUE(std::isinf(v));
}

TEST(AStar, RejectsANegativeCostFactor) {
  AStarOptions options;
  options.cost_factor = -0.5;
  EXPECT_THROW(AStarPlanner{options}, std::invalid_argument);
}

}  // namespace
}  // namespace explore::nav
