#include "explore/slam/scan.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "explore/slam/keyframe_selector.hpp"

namespace explore::slam {
namespace {

LaserScan FourBeams(std::vector<float> ranges) {
  LaserScan s;
  s.angle_min_rad = 0.0;
  s.angle_increment_rad = M_PI / 2.0;
  s.range_min_m = 0.1;
  s.range_max_m = 10.0;
  s.ranges_m = std::move(ranges);
  return s;
}

TEST(PreprocessScan, SplitsHitsMissesAndInvalidReadings) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // beam 0: hit at 2 m; 1: NaN; 2: +inf (no return); 3: -inf (too close)
  ScanPreprocessOptions o;
  o.miss_range_m = 4.0;
  const PointScan p = PreprocessScan(FourBeams({2.0f, nan, inf, -inf}), Pose2{}, o);
  ASSERT_EQ(p.points_m.size(), 1u);
  EXPECT_NEAR(p.points_m[0].x(), 2.0, 1e-6);
  EXPECT_NEAR(p.points_m[0].y(), 0.0, 1e-6);
  ASSERT_EQ(p.misses_m.size(), 1u);  // +inf clears free space up to miss_range_m, no endpoint
  EXPECT_NEAR(p.misses_m[0].x(), -4.0, 1e-5);
  EXPECT_NEAR(p.misses_m[0].y(), 0.0, 1e-5);
}

TEST(PreprocessScan, MaxRangeReadingsAndTooShortOnes) {
  ScanPreprocessOptions o;
  o.max_range_m = 5.0;
  o.miss_range_m = 3.0;
  // 10 m = the sensor's range_max: no return; 7 m: beyond max_range_m; 0.05 m: too short.
  const PointScan p = PreprocessScan(FourBeams({10.0f, 7.0f, 0.05f, 1.0f}), Pose2{}, o);
  ASSERT_EQ(p.points_m.size(), 1u);
  EXPECT_NEAR(p.points_m[0].y(), -1.0, 1e-6);
  ASSERT_EQ(p.misses_m.size(), 2u);
  for (const Eigen::Vector2f& m : p.misses_m) EXPECT_NEAR(m.norm(), 3.0, 1e-5);
}

TEST(PreprocessScan, SensorPoseAndDecimation) {
  ScanPreprocessOptions o;
  o.decimation = 2;
  const Pose2 sensor{0.5, 0.0, M_PI / 2.0};
  const PointScan p = PreprocessScan(FourBeams({1.0f, 1.0f, 2.0f, 2.0f}), sensor, o);
  ASSERT_EQ(p.points_m.size(), 2u);  // beams 0 and 2
  EXPECT_NEAR(p.origin_m.x(), 0.5, 1e-6);
  EXPECT_NEAR(p.points_m[0].x(), 0.5, 1e-6);  // beam 0 points along the sensor's +x = base +y
  EXPECT_NEAR(p.points_m[0].y(), 1.0, 1e-6);
  EXPECT_NEAR(p.points_m[1].x(), 0.5, 1e-6);
  EXPECT_NEAR(p.points_m[1].y(), -2.0, 1e-6);
}

TEST(PreprocessScan, AllInvalidGivesNothing) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const PointScan p = PreprocessScan(FourBeams({nan, nan, nan, nan}), Pose2{}, {});
  EXPECT_TRUE(p.points_m.empty());
  EXPECT_TRUE(p.misses_m.empty());
}

TEST(VoxelFilter, OneMeanPointPerCell) {
  const std::vector<Eigen::Vector2f> pts = {{0.01f, 0.01f}, {0.03f, 0.03f}, {0.51f, 0.0f}};
  const auto out = VoxelFilter(pts, 0.1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].x(), 0.02, 1e-6);
  EXPECT_NEAR(out[1].x(), 0.51, 1e-6);
}

TEST(KeyframeSelector, TravelThresholds) {
  KeyframeSelector k(KeyframeSelectorOptions{});
  EXPECT_TRUE(k.IsKeyframe({0, 0, 0}));
  k.Accept({0, 0, 0});
  EXPECT_FALSE(k.IsKeyframe({0.1, 0.1, 0.1}));
  EXPECT_TRUE(k.IsKeyframe({0.2, 0.0, 0.0}));
  EXPECT_TRUE(k.IsKeyframe({0.0, 0.0, 0.18}));
  k.Reset();
  EXPECT_TRUE(k.IsKeyframe({0, 0, 0}));
}

}  // namespace
}  // namespace explore::slam
