#include "explore/nav/costmap.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace explore::nav {
namespace {

grid::GridMap EmptyMap(int w, int h, double res) {
  grid::GridMap m;
  m.width = w;
  m.height = h;
  m.resolution_m = res;
  m.cells.assign(static_cast<size_t>(w) * h, grid::GridMap::kFree);
  return m;
}

TEST(Costmap, InflatesWithTheCostmap2dProfile) {
  grid::GridMap m = EmptyMap(41, 41, 0.05);
  m.cells[20 * 41 + 20] = 100;
  CostmapOptions o;
  o.inscribed_radius_m = 0.09;
  o.inflation_radius_m = 0.5;
  o.cost_scaling_factor = 10.0;
  Costmap c(o);
  c.SetMap(m);
  EXPECT_EQ(c.cost(20, 20), Costmap::kLethal);
  EXPECT_EQ(c.cost(21, 20), Costmap::kInscribed);  // 0.05 m
  EXPECT_FLOAT_EQ(c.distance_m(23, 24), 0.25f);      // 3-4-5 triangle, 0.05 m cells
  EXPECT_EQ(c.cost(23, 24), static_cast<uint8_t>(std::lround(252 * std::exp(-10 * (0.25 - 0.09)))));
  EXPECT_EQ(c.cost(20, 31), 0);  // 0.55 m: beyond the inflation radius
  EXPECT_EQ(c.cost(0, 0), 0);
}

TEST(Costmap, UnknownCellsFollowTheOption) {
  grid::GridMap m = EmptyMap(10, 10, 0.1);
  m.cells[55] = -1;
  CostmapOptions o;
  o.unknown_cost = 20;
  Costmap traversable(o);
  traversable.SetMap(m);
  EXPECT_EQ(traversable.cost(5, 5), 20);
  EXPECT_TRUE(traversable.Traversable(5, 5));
  o.unknown_is_traversable = false;
  Costmap blocked(o);
  blocked.SetMap(m);
  EXPECT_EQ(blocked.cost(5, 5), Costmap::kNoInformation);
  EXPECT_FALSE(blocked.Traversable(5, 5));
}

TEST(Costmap, IncrementalUpdatesMatchAFullRebuild) {
  std::mt19937 rng(3);
  grid::GridMap m = EmptyMap(120, 90, 0.05);
  for (auto& v : m.cells) v = (rng() % 100) < 3 ? 100 : 0;
  Costmap inc;
  inc.SetMap(m);
  for (int round = 0; round < 5; ++round) {
    for (int k = 0; k < 4; ++k) m.cells[rng() % m.cells.size()] = (round % 2) ? 0 : 100;
    const int64_t touched = inc.SetMap(m);
    EXPECT_LT(touched, static_cast<int64_t>(m.cells.size()));
    std::vector<Eigen::Vector2d> scan{{1.0 + 0.1 * round, 2.0}, {3.0, 1.5}};
    inc.SetScanObstacles(scan);
    Costmap full;
    full.SetMap(m);
    full.SetScanObstacles(scan);
    for (int y = 0; y < m.height; ++y) {
      for (int x = 0; x < m.width; ++x) {
        ASSERT_EQ(inc.cost(x, y), full.cost(x, y)) << x << "," << y << " round " << round;
        ASSERT_FLOAT_EQ(inc.distance_m(x, y), full.distance_m(x, y));
      }
    }
  }
  EXPECT_EQ(inc.SetMap(m), 0);  // nothing changed, nothing recomputed
}

TEST(Costmap, DistanceFieldIsExactEuclidean) {
  std::mt19937 rng(5);
  grid::GridMap m = EmptyMap(60, 50, 0.1);
  std::vector<std::pair<int, int>> obstacles;
  for (int k = 0; k < 25; ++k) {
    const int x = rng() % 60, y = rng() % 50;
    m.cells[y * 60 + x] = 100;
    obstacles.emplace_back(x, y);
  }
  CostmapOptions o;
  o.inflation_radius_m = 10.0;
  Costmap c(o);
  c.SetMap(m);
  for (int y = 0; y < 50; ++y) {
    for (int x = 0; x < 60; ++x) {
      double best = 1e9;
      for (auto [ox, oy] : obstacles) best = std::min(best, std::hypot(ox - x, oy - y) * 0.1);
      ASSERT_NEAR(c.distance_m(x, y), std::min(best, 10.1), 1e-5) << x << "," << y;
    }
  }
}

}  // namespace
}  // namespace explore::nav
