#include "explore/slam/occupancy_mapper.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace explore::slam {
namespace {

// A scan of a square room of half-side 3 m seen from the pose, with a few no-return beams.
PointScan RoomScan(const Pose2& pose, std::mt19937* rng) {
  PointScan scan;
  scan.origin_m = {0.1f, 0.0f};
  std::uniform_real_distribution<double> noise(-0.01, 0.01);
  for (int k = 0; k < 180; ++k) {
    const double a = k * 2.0 * M_PI / 180.0;
    const double wa = a + pose.yaw;  // world direction
    const double dx = std::cos(wa), dy = std::sin(wa);
    const double tx = dx > 0 ? (3.0 - pose.x) / dx : (-3.0 - pose.x) / dx;
    const double ty = dy > 0 ? (3.0 - pose.y) / dy : (-3.0 - pose.y) / dy;
    const double r = std::min(std::abs(dx) > 1e-9 ? tx : 1e9, std::abs(dy) > 1e-9 ? ty : 1e9);
    const Eigen::Vector2f p(static_cast<float>((r + noise(*rng)) * std::cos(a)),
                            static_cast<float>((r + noise(*rng)) * std::sin(a)));
    (k % 17 == 0 ? scan.misses_m : scan.points_m).push_back(p);
  }
  return scan;
}

void ExpectSameGrid(const grid::GridMap& a, const grid::GridMap& b, int step) {
  ASSERT_EQ(a.width, b.width) << step;
  ASSERT_EQ(a.height, b.height) << step;
  EXPECT_DOUBLE_EQ(a.origin_x_m, b.origin_x_m) << step;
  EXPECT_DOUBLE_EQ(a.origin_y_m, b.origin_y_m) << step;
  EXPECT_EQ(a.cells, b.cells) << step;
}

TEST(OccupancyMapper, IncrementalBuildsEqualBuildsFromScratch) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Pose2> poses;
  std::vector<PointScan> storage;
  storage.reserve(40);
  OccupancyMapper mapper;
  for (int step = 0; step < 40; ++step) {
    // Later keyframes leave the first room, so the kept grid has to grow.
    const double shift = step < 20 ? 0.0 : 6.0;
    poses.push_back({u(rng) + shift, u(rng), u(rng)});
    storage.push_back(RoomScan({poses.back().x - shift, poses.back().y, poses.back().yaw}, &rng));
    std::vector<const PointScan*> scans;
    for (const PointScan& s : storage) scans.push_back(&s);
    const grid::GridMap incremental = mapper.Build(poses, scans, 0.05);
    ExpectSameGrid(incremental, BuildOccupancyGrid(poses, scans, 0.05, {}), step);
    if (step == 30) {
      // An optimisation moves an old keyframe: the mapper starts over, still equal.
      poses[3].x += 0.02;
      const int64_t before = mapper.rebuilds();
      ExpectSameGrid(mapper.Build(poses, scans, 0.05), BuildOccupancyGrid(poses, scans, 0.05, {}),
                     step);
      EXPECT_EQ(mapper.rebuilds(), before + 1);
    }
  }
  EXPECT_EQ(mapper.rebuilds(), 2);  // the first Build and the moved keyframe
}

}  // namespace
}  // namespace explore::slam
