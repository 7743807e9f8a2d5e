#include "explore/slam/likelihood_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace explore::slam {
namespace {

// 12 random points in [x0, x0 + dx] x [y0, y0 + dy] on a grid over [0, 0.43] x [0, 0.27] (a
// size that the factors do not divide, so the last sub-grid rows and columns are partial).
LikelihoodGrid RandomGrid(float x0, float y0, float dx, float dy) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Eigen::Vector2f> points(12);
  for (auto& p : points) p = {x0 + u(rng) * dx, y0 + u(rng) * dy};
  return LikelihoodGrid::Build(points, {0.0, 0.0}, {0.43, 0.27}, 0.02, 0.03);
}

TEST(CoarseGrid, CellsAreTheMaximaOfTheFineCellsAroundThem) {
  const LikelihoodGrid fine = RandomGrid(0.0f, 0.0f, 0.43f, 0.27f);
  ASSERT_EQ(fine.width(), 22);
  ASSERT_EQ(fine.height(), 14);
  for (int factor : {1, 3, 4}) {
    const CoarseGrid coarse = CoarseGrid::Build(fine, factor);
    ASSERT_EQ(coarse.sub_width(), (22 + factor - 1) / factor);
    ASSERT_EQ(coarse.sub_height(), (14 + factor - 1) / factor);
    const int lo = -(factor / 2);
    for (int y = 0; y < 14; ++y) {
      for (int x = 0; x < 22; ++x) {
        uint8_t m = 0;
        for (int v = std::max(0, y + lo); v < std::min(14, y + lo + factor); ++v) {
          for (int u = std::max(0, x + lo); u < std::min(22, x + lo + factor); ++u) {
            m = std::max(m, fine.at(u, v));
          }
        }
        EXPECT_EQ(coarse.at(x, y), m) << "factor " << factor << " cell " << x << "," << y;
      }
    }
  }
}

TEST(CoarseGrid, ScoresBoundTheFineScoresOfTheTranslationsTheyCover) {
  // The property the coarse-to-fine search relies on: points at fine cells c_k, coarse score at
  // a translation t >= fine score at t + d for each d in [-f/2, f - f/2)^2. The field is zero
  // near the grid's edges (as the matcher's grids are), where the coarse cells outside are
  // not stored.
  const LikelihoodGrid fine = RandomGrid(0.13f, 0.121f, 0.15f, 0.017f);
  const int factor = 4, lo = -(factor / 2);
  const CoarseGrid coarse = CoarseGrid::Build(fine, factor);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> ux(0, 21), uy(0, 13);
  std::vector<std::pair<int, int>> cells(30);
  for (auto& c : cells) c = {ux(rng), uy(rng)};
  auto fine_at = [&](int x, int y) { return x < 0 || y < 0 || x >= 22 || y >= 14 ? 0 : fine.at(x, y); };
  auto coarse_at = [&](int x, int y) {
    return x < 0 || y < 0 || x >= 22 || y >= 14 ? 0 : coarse.at(x, y);
  };
  for (int ty = -8; ty <= 8; ty += factor) {
    for (int tx = -8; tx <= 8; tx += factor) {
      int bound = 0;
      for (const auto& [x, y] : cells) bound += coarse_at(x + tx, y + ty);
      for (int dy = lo; dy < lo + factor; ++dy) {
        for (int dx = lo; dx < lo + factor; ++dx) {
          int score = 0;
          for (const auto& [x, y] : cells) score += fine_at(x + tx + dx, y + ty + dy);
          EXPECT_LE(score, bound) << tx << "," << ty << " + " << dx << "," << dy;
        }
      }
    }
  }
}

TEST(LikelihoodGrid, AddingPointsEqualsBuildingWithThem) {
  // Points more than a cell apart (the voxel filter keeps each as it is): a grid built from A and
  // extended by B, with its coarse level updated, equals the grids built from A and B at once.
  std::vector<Eigen::Vector2f> a, b;
  for (int i = 0; i < 8; ++i) a.emplace_back(0.03f + 0.05f * i, 0.06f);
  for (int i = 0; i < 5; ++i) b.emplace_back(0.31f, 0.09f + 0.033f * i);
  std::vector<Eigen::Vector2f> both = a;
  both.insert(both.end(), b.begin(), b.end());
  const Eigen::Vector2d lo(0.0, 0.0), hi(0.43, 0.27);
  LikelihoodGrid grown = LikelihoodGrid::Build(a, lo, hi, 0.02, 0.03);
  const LikelihoodGrid whole = LikelihoodGrid::Build(both, lo, hi, 0.02, 0.03);
  for (int factor : {3, 4}) {
    LikelihoodGrid fine = grown;
    CoarseGrid coarse = CoarseGrid::Build(fine, factor);
    const CellBox changed = fine.Add(b, 0.03);
    EXPECT_FALSE(changed.empty());
    coarse.Update(fine, changed);
    const CoarseGrid expected = CoarseGrid::Build(whole, factor);
    for (int y = 0; y < whole.height(); ++y) {
      for (int x = 0; x < whole.width(); ++x) {
        ASSERT_EQ(fine.at(x, y), whole.at(x, y)) << x << "," << y;
        ASSERT_EQ(coarse.at(x, y), expected.at(x, y)) << "factor " << factor << " " << x << "," << y;
      }
    }
  }
  // Nothing to add: nothing changes.
  EXPECT_TRUE(grown.Add({}, 0.03).empty());
}

}  // namespace
}  // namespace explore::slam
