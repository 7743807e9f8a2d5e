#include "explore/slam/likelihood_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace explore::slam {
namespace {

TEST(LikelihoodGrid, MaxPooledCellsAreTheMaximaOfTheCellsTheyCover) {
  // Sizes that the factors do not divide, so the last row and column cover fewer cells.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Eigen::Vector2f> points(12);
  for (auto& p : points) p = {u(rng) * 0.43f, u(rng) * 0.27f};
  const LikelihoodGrid fine =
      LikelihoodGrid::Build(points, {0.0, 0.0}, {0.43, 0.27}, 0.02, 0.03);
  ASSERT_EQ(fine.width(), 22);
  ASSERT_EQ(fine.height(), 14);
  for (int factor : {1, 3, 4}) {
    const LikelihoodGrid coarse = fine.MaxPooled(factor);
    ASSERT_EQ(coarse.width(), (22 + factor - 1) / factor);
    ASSERT_EQ(coarse.height(), (14 + factor - 1) / factor);
    EXPECT_DOUBLE_EQ(coarse.resolution_m(), 0.02 * factor);
    for (int yc = 0; yc < coarse.height(); ++yc) {
      for (int xc = 0; xc < coarse.width(); ++xc) {
        uint8_t m = 0;
        for (int y = yc * factor; y < std::min(14, (yc + 1) * factor); ++y) {
          for (int x = xc * factor; x < std::min(22, (xc + 1) * factor); ++x) {
            m = std::max(m, fine.at(x, y));
          }
        }
        EXPECT_EQ(coarse.at(xc, yc), m) << "factor " << factor << " cell " << xc << "," << yc;
      }
    }
  }
}

}  // namespace
}  // namespace explore::slam
