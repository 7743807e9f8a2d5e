// Scan matching, loop closing and mapping on a synthetic ring corridor with an exact ray caster.
#include "explore/slam/slam.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/LU>
#include <gtest/gtest.h>

namespace explore::slam {
namespace {

// A 10 x 8 m room around a 5 x 3 m block (a ring corridor), with pillars for features.
std::vector<Box2> RingWorld() {
  return {
      {-5.2, -4.2, 5.2, -4.0}, {-5.2, 4.0, 5.2, 4.2}, {-5.2, -4.0, -5.0, 4.0}, {5.0, -4.0, 5.2, 4.0},
      {-2.5, -1.5, 2.5, 1.5},  {-4.3, -3.6, -3.9, -3.2}, {1.0, 3.5, 1.4, 4.0}, {4.4, 0.5, 5.0, 0.8},
      {-1.0, -4.0, -0.7, -3.5}, {-5.0, 1.2, -4.6, 1.5}, {3.0, -2.2, 3.3, -1.9}, {-3.4, 2.3, -3.1, 2.6},
  };
}

bool InsideAny(const std::vector<Box2>& boxes, double x, double y) {
  for (const Box2& b : boxes) {
    if (x >= b.min_x && x <= b.max_x && y >= b.min_y && y <= b.max_y) return true;
  }
  return false;
}

// Exact distance along a ray to the first box (slab test), +inf when nothing is hit.
double CastRay(const std::vector<Box2>& boxes, double ox, double oy, double dx, double dy) {
  double best = std::numeric_limits<double>::infinity();
  for (const Box2& b : boxes) {
    double t0 = 0.0, t1 = best;
    const double o[2] = {ox, oy}, d[2] = {dx, dy};
    const double lo[2] = {b.min_x, b.min_y}, hi[2] = {b.max_x, b.max_y};
    bool hit = true;
    for (int a = 0; a < 2 && hit; ++a) {
      if (std::abs(d[a]) < 1e-12) {
        hit = o[a] >= lo[a] && o[a] <= hi[a];
        continue;
      }
      double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      hit = t0 <= t1;
    }
    if (hit) best = std::min(best, t0);
  }
  return best;
}

LaserScan Scan(const std::vector<Box2>& world, const Pose2& pose, double stamp_s,
               std::mt19937* rng, double noise_m = 0.005) {
  LaserScan s;
  s.stamp_s = stamp_s;
  s.angle_min_rad = -M_PI;
  s.angle_increment_rad = 2.0 * M_PI / 360;
  s.range_min_m = 0.1;
  s.range_max_m = 10.0;
  std::normal_distribution<double> noise(0.0, noise_m);
  for (int i = 0; i < 360; ++i) {
    const double a = pose.yaw + s.angle_min_rad + i * s.angle_increment_rad;
    double r = CastRay(world, pose.x, pose.y, std::cos(a), std::sin(a));
    if (r > s.range_max_m) {
      s.ranges_m.push_back(std::numeric_limits<float>::infinity());
      continue;
    }
    if (rng) r += noise(*rng);
    s.ranges_m.push_back(static_cast<float>(r));
  }
  return s;
}

TEST(CorrelativeScanMatcher, RecoversAKnownTransform) {
  const auto world = RingWorld();
  std::mt19937 rng(1);
  const Pose2 a{-3.7, -2.6, 0.3};
  const Pose2 b = Compose(a, Pose2{0.23, -0.14, 0.07});
  const PointScan sa = PreprocessScan(Scan(world, a, 0.0, &rng), Pose2{}, {});
  const PointScan sb = PreprocessScan(Scan(world, b, 0.1, &rng), Pose2{}, {});
  CorrelativeScanMatcher matcher(CorrelativeScanMatcherOptions{});
  // The guess is off by 12 cm and 3 degrees.
  const Pose2 guess = Compose(b, Pose2{0.1, -0.07, -0.05});
  const MatchResult m = matcher.Match(TransformPoints(sa.points_m, a), sb.points_m, guess, true);
  EXPECT_GT(m.response, 0.6);
  EXPECT_LT(std::hypot(m.pose.x - b.x, m.pose.y - b.y), 0.01);
  EXPECT_LT(std::abs(NormalizeAngle(m.pose.yaw - b.yaw)), 0.5 * M_PI / 180.0);
  EXPECT_GT(m.covariance.determinant(), 0.0);
}

TEST(CorrelativeScanMatcher, NoMapGivesZeroResponse) {
  CorrelativeScanMatcher matcher(CorrelativeScanMatcherOptions{});
  const std::vector<Eigen::Vector2f> no_map, scan = {{1.0f, 0.0f}};
  const MatchResult m = matcher.Match(no_map, scan, Pose2{1, 2, 3}, true);
  EXPECT_EQ(m.response, 0.0);
  EXPECT_EQ(m.pose.x, 1.0);
}

TEST(PoseGraph, LoopEdgeRemovesDrift) {
  // A square of four unit steps whose odometry claims slightly too much turning.
  PoseGraph g;
  const double bias = 0.05;
  Pose2 p;
  g.AddNode(p);
  Eigen::Matrix3d cov = Eigen::Vector3d(0.01, 0.01, 0.01).asDiagonal();
  for (int i = 1; i <= 4; ++i) {
    const Pose2 step{1.0, 0.0, M_PI / 2 + bias};
    p = Compose(p, step);
    g.AddNode(p);
    g.AddEdge(i - 1, i, step, cov, EdgeType::kSequential);
  }
  // Node 4 is node 0 again, measured precisely.
  g.AddEdge(0, 4, Pose2{0.0, 0.0, 0.0}, Eigen::Matrix3d::Identity() * 1e-4, EdgeType::kLoopClosure);
  const double before = std::hypot(g.pose(4).x, g.pose(4).y);
  ASSERT_TRUE(g.Optimize());
  EXPECT_GT(before, 0.1);
  EXPECT_LT(std::hypot(g.pose(4).x, g.pose(4).y), 0.02);
  EXPECT_DOUBLE_EQ(g.pose(0).x, 0.0);  // the first pose is fixed
}

// Drives laps of the ring corridor with drifting odometry.
struct Run {
  std::vector<Pose2> truth;
  Slam slam;
  explicit Run(const SlamOptions& o) : slam(o) {}
};

std::vector<Pose2> RingPath(double step_m, double laps) {
  // Corridor centre line: a rectangle of 7.5 x 5.5 m, driven counter-clockwise.
  const std::vector<Eigen::Vector2d> corners = {{-3.75, -2.75}, {3.75, -2.75}, {3.75, 2.75}, {-3.75, 2.75}};
  std::vector<Pose2> path;
  const double perimeter = 2 * (7.5 + 5.5);
  for (double s = 0.0; s < laps * perimeter; s += step_m) {
    double d = std::fmod(s, perimeter);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % 4];
      const double len = (b - a).norm();
      if (d <= len) {
        const Eigen::Vector2d p = a + (b - a) * (d / len);
        path.push_back({p.x(), p.y(), std::atan2(b.y() - a.y(), b.x() - a.x())});
        break;
      }
      d -= len;
    }
  }
  return path;
}

TEST(Slam, ClosesALoopWithInjectedDrift) {
  const auto world = RingWorld();
  std::mt19937 rng(7);
  const std::vector<Pose2> path = RingPath(0.05, 1.3);
  Slam slam;
  // Odometry: 3% too long and 4 degrees of heading error per metre travelled.
  Pose2 odom = path.front();
  std::vector<Pose2> odoms{odom};
  for (size_t i = 1; i < path.size(); ++i) {
    Pose2 d = Between(path[i - 1], path[i]);
    const double dist = std::hypot(d.x, d.y);
    d.x *= 1.03;
    d.y *= 1.03;
    d.yaw += 0.07 * dist;
    odom = Compose(odom, d);
    odoms.push_back(odom);
  }
  for (size_t i = 0; i < path.size(); ++i) {
    slam.AddScan(Scan(world, path[i], 0.1 * i, &rng), odoms[i]);
  }
  EXPECT_GE(slam.stats().loop_closures, 1);
  EXPECT_GT(std::hypot(odoms.back().x - path.back().x, odoms.back().y - path.back().y), 0.5);
  // Keyframe poses against the truth, after aligning the first (the map frame starts at odom).
  const std::vector<Pose2> poses = slam.KeyframePoses();
  double sq = 0.0;
  for (size_t k = 0; k < poses.size(); ++k) {
    const size_t i = static_cast<size_t>(std::lround(slam.keyframes()[k].stamp_s / 0.1));
    const Pose2 est = Compose(Compose(path.front(), Between(odoms.front(), poses[0])),
                              Between(poses[0], poses[k]));
    sq += std::pow(est.x - path[i].x, 2) + std::pow(est.y - path[i].y, 2);
  }
  EXPECT_LT(std::sqrt(sq / poses.size()), 0.05);  // ATE RMSE under 5 cm

  // The map agrees with the world on at least 95% of the observed cells.
  const grid::GridMap map = slam.BuildMap(0.05);
  int observed = 0, agree = 0;
  for (int cy = 0; cy < map.height; ++cy) {
    for (int cx = 0; cx < map.width; ++cx) {
      const int8_t v = map.at(cx, cy);
      if (v < 0) continue;
      ++observed;
      double x, y;
      map.CellCenter(cx, cy, &x, &y);
      const double r = map.resolution_m;
      bool near_solid = false;  // within a cell of a wall: the wall's cells either way
      for (double ox : {-r, 0.0, r}) {
        for (double oy : {-r, 0.0, r}) near_solid |= InsideAny(world, x + ox, y + oy);
      }
      const bool solid = InsideAny(world, x, y);
      agree += v == 0 ? !solid || near_solid : near_solid;
    }
  }
  ASSERT_GT(observed, 10000);
  EXPECT_GE(static_cast<double>(agree) / observed, 0.95);
}

TEST(Slam, StandingStillAddsNothing) {
  const auto world = RingWorld();
  Slam slam;
  const Pose2 p{-3.75, -2.75, 0.0};
  for (int i = 0; i < 200; ++i) slam.AddScan(Scan(world, p, 0.1 * i, nullptr), p);
  EXPECT_EQ(slam.keyframes().size(), 1u);
  EXPECT_EQ(slam.graph().num_nodes(), 1);
  EXPECT_EQ(slam.stats().scans, 200);
  slam.Reset();
  EXPECT_TRUE(slam.keyframes().empty());
  EXPECT_EQ(slam.graph().num_nodes(), 0);
}

TEST(Slam, EmptyAndNanScansAreSkipped) {
  Slam slam;
  LaserScan s;
  s.angle_increment_rad = 0.01;
  s.range_max_m = 10.0;
  EXPECT_FALSE(slam.AddScan(s, Pose2{}));
  s.ranges_m.assign(100, std::numeric_limits<float>::quiet_NaN());
  EXPECT_FALSE(slam.AddScan(s, Pose2{}));
  EXPECT_EQ(slam.stats().skipped_scans, 2);
  EXPECT_TRUE(slam.keyframes().empty());
}

TEST(Slam, Deterministic) {
  const auto world = RingWorld();
  const std::vector<Pose2> path = RingPath(0.1, 0.4);
  auto run = [&] {
    std::mt19937 rng(3);
    Slam slam;
    for (size_t i = 0; i < path.size(); ++i) slam.AddScan(Scan(world, path[i], 0.1 * i, &rng), path[i]);
    return slam.KeyframePoses();
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].yaw, b[i].yaw);
  }
}

}  // namespace
}  // namespace explore::slam
