#include "explore/nav/costmap.hpp"

#include <gtest/gtest.h>

#include <algorithm>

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
  // Costs go by the clearance to the obstacle cell's edge: centre distance - 0.025 m.
  EXPECT_EQ(c.cost(20, 20), Costmap::kLethal);
  EXPECT_EQ(c.cost(21, 20), Costmap::kInscribed);  // 0.05 m: 0.025 m clear
  EXPECT_EQ(c.cost(22, 20), Costmap::kInscribed);  // 0.10 m: 0.075 m clear
  EXPECT_LT(c.cost(23, 20), Costmap::kInscribed);  // 0.15 m: 0.125 m clear
  EXPECT_FLOAT_EQ(c.distance_m(23, 24), 0.25f);      // 3-4-5 triangle, 0.05 m cells
  EXPECT_EQ(c.cost(23, 24),
            static_cast<uint8_t>(std::lround(252 * std::exp(-10 * (0.225 - 0.09)))));
  EXPECT_GT(c.cost(20, 30), 0);  // 0.50 m: 0.475 m clear, inside the inflation radius
  EXPECT_EQ(c.cost(20, 31), 0);  // 0.55 m: 0.525 m clear, beyond it
  EXPECT_EQ(c.cost(0, 0), 0);
}

// An inflation radius below the inscribed one (no soft costs): the footprint's zone stays
// blocked and everything beyond it is free, not blocked for want of a distance.
TEST(Costmap, NoInflationKeepsOnlyTheInscribedZone) {
  grid::GridMap m = EmptyMap(41, 41, 0.05);
  m.cells[20 * 41 + 20] = 100;
  CostmapOptions o;
  o.inscribed_radius_m = 0.09;
  o.inflation_radius_m = 0.0;
  Costmap c(o);
  c.SetMap(m);
  EXPECT_EQ(c.cost(20, 20), Costmap::kLethal);
  EXPECT_EQ(c.cost(22, 20), Costmap::kInscribed);  // 0.075 m clear
  EXPECT_EQ(c.cost(23, 20), 0);                    // 0.125 m clear
  EXPECT_EQ(c.cost(0, 0), 0);
  EXPECT_TRUE(c.Traversable(30, 30));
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
        ASSERT_EQ(inc.padded_moves()[inc.Index(x, y)], full.padded_moves()[full.Index(x, y)])
            << x << "," << y << " round " << round;
      }
    }
  }
  EXPECT_EQ(inc.SetMap(m), 0);  // nothing changed, nothing recomputed
}

// Windows of work round groups of cells: near cells share one, far groups keep their own.
TEST(Costmap, MergeBoxesJoinsOnlyWhereOneWindowCostsLess) {
  std::vector<CellBox> boxes{{0, 0, 0, 0}, {3, 0, 3, 0}, {100, 100, 100, 100}};
  MergeBoxes(&boxes, 10);
  ASSERT_EQ(boxes.size(), 2u);
  std::sort(boxes.begin(), boxes.end(), [](const CellBox& a, const CellBox& b) { return a.x0 < b.x0; });
  EXPECT_EQ(boxes[0].x0, 0);
  EXPECT_EQ(boxes[0].x1, 3);
  EXPECT_EQ(boxes[1].x0, 100);
  EXPECT_EQ(boxes[1].y1, 100);
}

TEST(Costmap, MovesFollowTheCornerRule) {
  // 3 x 3 free map, no inflation, one obstacle at (2, 1) (right of the centre).
  grid::GridMap m = EmptyMap(3, 3, 1.0);
  m.cells[1 * 3 + 2] = 100;
  CostmapOptions o;
  o.inscribed_radius_m = 0.0;
  o.inflation_radius_m = 0.0;
  Costmap c(o);
  c.SetMap(m);
  auto moves = [&](int x, int y) { return static_cast<unsigned>(c.padded_moves()[c.Index(x, y)]); };
  // Centre: -x, +y, -y and the diagonals (-x+y), (-x-y); +x is the obstacle, and (+x+y),
  // (+x-y) would cut its corner.
  EXPECT_EQ(moves(1, 1), 0b10101110u);
  // Corner (0, 0): +x and +y (the map edge closes the rest), and (+x+y) with both beside free.
  EXPECT_EQ(moves(0, 0), 0b00010101u);
  // (2, 0), below the obstacle: only -x; (-x+y) would cut the obstacle's corner.
  EXPECT_EQ(moves(2, 0), 0b00000010u);
  // Freeing the obstacle updates its neighbours' moves too.
  m.cells[1 * 3 + 2] = 0;
  c.SetMap(m);
  EXPECT_EQ(moves(1, 1), 0xffu);
  EXPECT_EQ(moves(2, 0), 0b00100110u);
}

TEST(Costmap, DistanceFieldIsExactEuclideanUpToTheCap) {
  std::mt19937 rng(5);
  grid::GridMap m = EmptyMap(60, 50, 0.1);
  std::vector<std::pair<int, int>> obstacles;
  for (int k = 0; k < 25; ++k) {
    const int x = rng() % 60, y = rng() % 50;
    m.cells[y * 60 + x] = 100;
    obstacles.emplace_back(x, y);
  }
  // Distances are kept up to the inflation radius plus a cell: the whole map, and the robot's.
  for (const double inflation_m : {10.0, 0.5}) {
    CostmapOptions o;
    o.inflation_radius_m = inflation_m;
    Costmap c(o);
    c.SetMap(m);
    for (int y = 0; y < 50; ++y) {
      for (int x = 0; x < 60; ++x) {
        double best = 1e9;
        for (auto [ox, oy] : obstacles) best = std::min(best, std::hypot(ox - x, oy - y) * 0.1);
        ASSERT_NEAR(c.distance_m(x, y), std::min(best, inflation_m + 0.1), 1e-5)
            << x << "," << y << " inflation " << inflation_m;
      }
    }
  }
}

}  // namespace
}  // namespace explore::nav
