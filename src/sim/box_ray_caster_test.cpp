#include "explore/sim/box_ray_caster.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace explore::sim {
namespace {

// Reference: test every box with an exact slab test, no acceleration structure.
double BruteForce(const std::vector<Box2>& boxes, double ox, double oy, double dx, double dy,
                  double max_range) {
  double best = std::numeric_limits<double>::infinity();
  for (const Box2& b : boxes) {
    double t0 = -1e300, t1 = 1e300;
    auto slab = [&](double o, double d, double lo, double hi) {
      if (std::abs(d) < 1e-300) {
        if (o < lo || o > hi) t1 = -1e300;
        return;
      }
      double a = (lo - o) / d, c = (hi - o) / d;
      if (a > c) std::swap(a, c);
      t0 = std::max(t0, a);
      t1 = std::min(t1, c);
    };
    slab(ox, dx, b.min_x, b.max_x);
    slab(oy, dy, b.min_y, b.max_y);
    if (t0 <= t1 && t1 >= 0.0) best = std::min(best, std::max(t0, 0.0));
  }
  return best <= max_range ? best : std::numeric_limits<double>::infinity();
}

TEST(BoxRayCaster, HitsFacesExactly) {
  BoxRayCaster caster({{2.0, -1.0, 3.0, 1.0}}, 0.5);
  EXPECT_DOUBLE_EQ(caster.Cast(0.0, 0.0, 1.0, 0.0, 10.0), 2.0);
  EXPECT_TRUE(std::isinf(caster.Cast(0.0, 0.0, -1.0, 0.0, 10.0)));
  EXPECT_TRUE(std::isinf(caster.Cast(0.0, 0.0, 1.0, 0.0, 1.5)));  // beyond max range
  EXPECT_DOUBLE_EQ(caster.Cast(2.5, 0.0, 1.0, 0.0, 10.0), 0.0);   // origin inside
  const double d = std::sqrt(0.5);
  EXPECT_NEAR(caster.Cast(0.0, -1.0, d, d, 10.0), 2.0 * std::sqrt(2.0), 1e-12);
}

TEST(BoxRayCaster, OriginOutsideTheGrid) {
  BoxRayCaster caster({{0.0, 0.0, 1.0, 1.0}, {4.0, 0.0, 5.0, 1.0}}, 0.25);
  EXPECT_DOUBLE_EQ(caster.Cast(-3.0, 0.5, 1.0, 0.0, 10.0), 3.0);
  EXPECT_DOUBLE_EQ(caster.Cast(10.0, 0.5, -1.0, 0.0, 10.0), 5.0);
  EXPECT_TRUE(std::isinf(caster.Cast(-3.0, 5.0, 1.0, 0.0, 10.0)));
}

TEST(BoxRayCaster, MatchesBruteForceOnRandomBoxes) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-10.0, 10.0), size(0.05, 1.5), ang(-M_PI, M_PI);
  std::vector<Box2> boxes;
  for (int i = 0; i < 200; ++i) {
    const double x = pos(rng), y = pos(rng);
    boxes.push_back({x, y, x + size(rng), y + size(rng)});
  }
  for (double bin : {0.2, 0.5, 2.0}) {
    BoxRayCaster caster(boxes, bin);
    for (int i = 0; i < 5000; ++i) {
      const double ox = pos(rng), oy = pos(rng), a = ang(rng);
      const double dx = std::cos(a), dy = std::sin(a);
      const double expected = BruteForce(boxes, ox, oy, dx, dy, 10.0);
      const double got = caster.Cast(ox, oy, dx, dy, 10.0);
      if (std::isinf(expected)) {
        EXPECT_TRUE(std::isinf(got)) << i;
      } else {
        EXPECT_NEAR(got, expected, 1e-9) << i;
      }
    }
  }
}

TEST(BoxRayCaster, AxisAlignedRaysAlongBinBorders) {
  BoxRayCaster caster({{1.0, 1.0, 2.0, 2.0}}, 0.5);
  EXPECT_DOUBLE_EQ(caster.Cast(0.0, 1.0, 1.0, 0.0, 10.0), 1.0);  // grazing the bottom face
  EXPECT_DOUBLE_EQ(caster.Cast(1.5, 0.0, 0.0, 1.0, 10.0), 1.0);
  EXPECT_DOUBLE_EQ(caster.Cast(1.5, 5.0, 0.0, -1.0, 10.0), 3.0);
}

TEST(BoxRayCaster, FanMatchesSingleCasts) {
  BoxRayCaster caster({{-3.0, -3.0, 3.0, -2.5}, {-3.0, 2.5, 3.0, 3.0}, {-3.0, -3.0, -2.5, 3.0},
                       {2.5, -3.0, 3.0, 3.0}}, 0.5);
  std::vector<float> fan(720);
  const double inc = 2.0 * M_PI / 720;
  caster.CastFan(0.1, 0.2, 0.3, -M_PI, inc, 720, 10.0, fan.data());
  for (int i = 0; i < 720; i += 7) {
    const double a = 0.3 - M_PI + i * inc;
    EXPECT_NEAR(fan[i], caster.Cast(0.1, 0.2, std::cos(a), std::sin(a), 10.0), 1e-5) << i;
  }
}

TEST(BoxRayCaster, DistanceToNearest) {
  BoxRayCaster caster({{1.0, 0.0, 2.0, 1.0}}, 0.5);
  EXPECT_DOUBLE_EQ(caster.DistanceToNearest(0.0, 0.5, 5.0), 1.0);
  EXPECT_DOUBLE_EQ(caster.DistanceToNearest(1.5, 0.5, 5.0), 0.0);
  EXPECT_DOUBLE_EQ(caster.DistanceToNearest(-10.0, 0.5, 3.0), 3.0);
}

}  // namespace
}  // namespace explore::sim
