#include "explore/grid/grid_map.hpp"

#include <gtest/gtest.h>

namespace explore::grid {
namespace {

GridMap FromRows(const std::vector<std::string>& rows_top_first, double res = 1.0) {
  GridMap m;
  m.height = static_cast<int>(rows_top_first.size());
  m.width = static_cast<int>(rows_top_first[0].size());
  m.resolution_m = res;
  m.cells.resize(static_cast<size_t>(m.width) * m.height);
  for (int r = 0; r < m.height; ++r) {
    for (int c = 0; c < m.width; ++c) {
      const char ch = rows_top_first[r][c];
      m.cells[static_cast<size_t>(m.height - 1 - r) * m.width + c] =
          ch == '#' ? GridMap::kOccupied : ch == '?' ? GridMap::kUnknown : GridMap::kFree;
    }
  }
  return m;
}

double Area(const std::vector<Box2>& boxes) {
  double a = 0.0;
  for (const Box2& b : boxes) a += (b.max_x - b.min_x) * (b.max_y - b.min_y);
  return a;
}

TEST(MergeBlockingCells, MergesRunsIntoRectangles) {
  const GridMap m = FromRows({"####", "#..#", "#..#", "####"});
  const auto boxes = MergeBlockingCells(m, true);
  // Top row, bottom row, and the two side columns between them.
  ASSERT_EQ(boxes.size(), 4u);
  EXPECT_DOUBLE_EQ(Area(boxes), 12.0);
}

TEST(MergeBlockingCells, UnknownBlocksOnlyWhenAsked) {
  const GridMap m = FromRows({"??", ".."});
  EXPECT_EQ(MergeBlockingCells(m, false).size(), 0u);
  const auto boxes = MergeBlockingCells(m, true);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_DOUBLE_EQ(boxes[0].min_y, 1.0);
  EXPECT_DOUBLE_EQ(boxes[0].max_x, 2.0);
}

TEST(MergeBlockingCells, CoversExactlyTheBlockingCells) {
  const GridMap m = FromRows({"#.##.", "##.#.", "..###", "#...#"}, 0.5);
  const auto boxes = MergeBlockingCells(m, true);
  int blocking = 0;
  for (int8_t v : m.cells) blocking += v > 0;
  EXPECT_DOUBLE_EQ(Area(boxes), blocking * 0.25);
  for (int cy = 0; cy < m.height; ++cy) {
    for (int cx = 0; cx < m.width; ++cx) {
      double x, y;
      m.CellCenter(cx, cy, &x, &y);
      bool covered = false;
      for (const Box2& b : boxes) covered |= x > b.min_x && x < b.max_x && y > b.min_y && y < b.max_y;
      EXPECT_EQ(covered, m.at(cx, cy) > 0) << cx << "," << cy;
    }
  }
}

TEST(TargetExplored, NoFrontierCellWithinTheRadius) {
  // The only frontier cell is (5, 2): free, beside the unknown (6, 2). Occupied cells beside
  // unknown ones are no frontier.
  const GridMap m = FromRows({
      "#######",
      "#.....#",
      "#.....?",
      "#.....#",
      "#######",
  });
  EXPECT_TRUE(TargetExplored(m, 1.5, 2.5, 3.9, 65));    // (1, 2): 4 cells from it
  EXPECT_FALSE(TargetExplored(m, 1.5, 2.5, 4.0, 65));
  EXPECT_TRUE(TargetExplored(m, 5.5, 3.5, 0.9, 65));    // (5, 3): a diagonal away, sqrt 2 > 0.9
  EXPECT_FALSE(TargetExplored(m, 5.5, 3.5, 1.0, 65));
  EXPECT_FALSE(TargetExplored(m, 6.5, 2.5, 0.0, 65));   // the unknown cell itself
  EXPECT_FALSE(TargetExplored(m, 9.5, 2.5, 10.0, 65));  // beyond the grid
}

TEST(TargetExplored, ThresholdAndGridEdge) {
  GridMap m = FromRows({
      "#######",
      "#.....?",
      "#######",
  });
  m.cells[1 * m.width + 5] = 50;  // (5, 1), beside the unknown cell: free below 65 only
  EXPECT_TRUE(TargetExplored(m, 1.5, 1.5, 10.0, 50));
  EXPECT_FALSE(TargetExplored(m, 1.5, 1.5, 10.0, 65));
  // Beyond the grid is unknown: a free edge cell is a frontier cell.
  const GridMap open = FromRows({"...", "...", "..."});
  EXPECT_TRUE(TargetExplored(open, 1.5, 1.5, 0.5, 65));
  EXPECT_FALSE(TargetExplored(open, 1.5, 1.5, 1.0, 65));
}

TEST(GridMap, WorldToCellUsesOrigin) {
  GridMap m = FromRows({"...", "..."}, 0.1);
  m.origin_x_m = -1.0;
  m.origin_y_m = 2.0;
  int cx, cy;
  m.WorldToCell(-0.85, 2.15, &cx, &cy);
  EXPECT_EQ(cx, 1);
  EXPECT_EQ(cy, 1);
  EXPECT_EQ(m.CountFree(), 6);
}

TEST(GridMap, GrowToCoverAddsUnknownOnTheNeededSidesOnly) {
  GridMap m;
  m.width = 4;
  m.height = 3;
  m.resolution_m = 0.5;
  m.origin_x_m = 1.0;
  m.origin_y_m = -1.0;
  m.cells.assign(12, 0);
  m.cells[0] = 100;
  EXPECT_EQ(GrowToCover(m, 2.0, 0.0).width, 4);  // inside: unchanged
  const GridMap g = GrowToCover(m, -0.2, 1.3);     // 3 cells left, 2 rows up
  EXPECT_EQ(g.width, 7);
  EXPECT_EQ(g.height, 5);
  EXPECT_DOUBLE_EQ(g.origin_x_m, -0.5);
  EXPECT_DOUBLE_EQ(g.origin_y_m, -1.0);
  EXPECT_EQ(g.at(3, 0), 100);               // the old cell (0, 0), moved right by 3
  EXPECT_EQ(g.at(0, 4), GridMap::kUnknown);
  int cx, cy;
  g.WorldToCell(-0.2, 1.3, &cx, &cy);
  EXPECT_TRUE(g.InBounds(cx, cy));
}

}  // namespace
}  // namespace explore::grid
