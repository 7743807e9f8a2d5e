// Scan matching, loop closing and mapping on a synthetic ring corridor with an exact ray caster.
#include "explore/slam/slam.hpp"

#include "explore/grid/grid_map.hpp"
#include "explore/slam/field_cost.hpp"
#include "explore/grid/world.hpp"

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

// A 360-degree scan of num_beams from a laser mounted at `mount` on the robot at `pose`.
LaserScan Scan(const std::vector<Box2>& world, const Pose2& pose, double stamp_s,
               std::mt19937* rng, double noise_m = 0.005, int num_beams = 360,
               const Pose2& mount = Pose2{}) {
  LaserScan s;
  s.stamp_s = stamp_s;
  s.angle_min_rad = -M_PI;
  s.angle_increment_rad = 2.0 * M_PI / num_beams;
  s.range_min_m = 0.1;
  s.range_max_m = 10.0;
  const Pose2 laser = Compose(pose, mount);
  std::normal_distribution<double> noise(0.0, noise_m);
  for (int i = 0; i < num_beams; ++i) {
    const double a = laser.yaw + s.angle_min_rad + i * s.angle_increment_rad;
    double r = CastRay(world, laser.x, laser.y, std::cos(a), std::sin(a));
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

TEST(CorrelativeScanMatcher, SkippingTheCovarianceKeepsPoseAndResponse) {
  const auto world = RingWorld();
  std::mt19937 rng(2);
  const Pose2 a{2.1, 2.7, -0.4};
  const Pose2 b = Compose(a, Pose2{0.08, 0.05, -0.03});
  const PointScan sa = PreprocessScan(Scan(world, a, 0.0, &rng), Pose2{}, {});
  const PointScan sb = PreprocessScan(Scan(world, b, 0.1, &rng), Pose2{}, {});
  CorrelativeScanMatcher matcher(CorrelativeScanMatcherOptions{});
  const std::vector<Eigen::Vector2f> map = TransformPoints(sa.points_m, a);
  const MatchResult full = matcher.Match(map, sb.points_m, a, true);
  const MatchResult bare = matcher.Match(map, sb.points_m, a, true, Covariance::kSkip);
  EXPECT_EQ(bare.pose.x, full.pose.x);
  EXPECT_EQ(bare.pose.y, full.pose.y);
  EXPECT_EQ(bare.pose.yaw, full.pose.yaw);
  EXPECT_EQ(bare.response, full.response);
  EXPECT_EQ(bare.at_window_edge, full.at_window_edge);
  EXPECT_TRUE(bare.coarse_covariance.isApprox(full.coarse_covariance));
  EXPECT_TRUE(bare.covariance.isIdentity());
  EXPECT_FALSE(full.covariance.isIdentity());
}

TEST(CorrelativeScanMatcher, BranchAndBoundFindsWhatScoringEveryTranslationFinds) {
  // The loop matcher's wide window: the same pose, response and covariances either way, for
  // guesses near and far from the truth (a far one has many near-equal candidates).
  const auto world = RingWorld();
  std::mt19937 rng(3);
  const CorrelativeScanMatcherOptions o = DefaultLoopMatcherOptions();
  ASSERT_TRUE(o.branch_and_bound);
  CorrelativeScanMatcherOptions exhaustive = o;
  exhaustive.branch_and_bound = false;
  const Pose2 a{-3.7, -2.6, 0.3};
  const std::vector<Eigen::Vector2f> map =
      TransformPoints(PreprocessScan(Scan(world, a, 0.0, &rng), Pose2{}, {}).points_m, a);
  std::uniform_real_distribution<double> offset(-1.5, 1.5), turn(-0.3, 0.3);
  int compared = 0;
  for (int k = 0; k < 12; ++k) {
    const Pose2 b = Compose(a, Pose2{offset(rng), offset(rng), turn(rng)});
    if (InsideAny(world, b.x, b.y)) continue;
    ++compared;
    const PointScan sb = PreprocessScan(Scan(world, b, 0.1, &rng), Pose2{}, {});
    const Pose2 guess = Compose(b, Pose2{offset(rng), offset(rng), 0.5 * turn(rng)});
    for (bool penalize : {false, true}) {
      const MatchResult fast = CorrelativeScanMatcher(o).Match(map, sb.points_m, guess, penalize);
      const MatchResult ref =
          CorrelativeScanMatcher(exhaustive).Match(map, sb.points_m, guess, penalize);
      EXPECT_EQ(fast.pose.x, ref.pose.x) << k;
      EXPECT_EQ(fast.pose.y, ref.pose.y) << k;
      EXPECT_EQ(fast.pose.yaw, ref.pose.yaw) << k;
      EXPECT_EQ(fast.response, ref.response) << k;
      EXPECT_EQ(fast.at_window_edge, ref.at_window_edge) << k;
      EXPECT_EQ(fast.coarse_covariance, ref.coarse_covariance) << k;
      EXPECT_EQ(fast.covariance, ref.covariance) << k;
    }
  }
  EXPECT_GE(compared, 6);
}

TEST(CorrelativeScanMatcher, RefinementReachesTheMinimumOfItsCost) {
  // The refinement minimises 1/2 sum_i (w (1 - v_i / kMaxValue))^2 plus the prior
  // 1/2 (t_w^2 |t - t0|^2 + r_w^2 (yaw - yaw0)^2) around the lattice optimum (t0, yaw0).
  const auto world = RingWorld();
  const Pose2 a{-3.7, -2.6, 0.3};
  const Pose2 b = Compose(a, Pose2{0.131, -0.047, 0.0312});
  const PointScan sa = PreprocessScan(Scan(world, a, 0.0, nullptr), Pose2{}, {});
  const PointScan sb = PreprocessScan(Scan(world, b, 0.1, nullptr), Pose2{}, {});
  CorrelativeScanMatcherOptions o;
  const CorrelationMap map = CorrelativeScanMatcher(o).BuildMap(
      TransformPoints(sa.points_m, a), Eigen::Vector2d(-10, -10), Eigen::Vector2d(10, 10));
  const Pose2 guess = Compose(b, Pose2{0.05, 0.03, -0.02});
  o.refine = false;
  const Pose2 lattice = CorrelativeScanMatcher(o).Match(map, sb.points_m, guess, true).pose;
  o.refine = true;
  const Pose2 refined = CorrelativeScanMatcher(o).Match(map, sb.points_m, guess, true).pose;

  const FieldCost::Interpolator interpolator(map.fine.cells().data(), map.fine.width(),
                                             map.fine.height());
  const FieldCost field(&interpolator, &sb.points_m, map.fine.origin_m().x(),
                        map.fine.origin_m().y(), 1.0 / map.fine.resolution_m(),
                        1.0 / std::sqrt(static_cast<double>(sb.points_m.size())));
  auto cost = [&](const Pose2& p) {
    const double pose[3] = {p.x, p.y, p.yaw};
    const double* params[] = {pose};
    std::vector<double> r(field.num_residuals());
    EXPECT_TRUE(field.Evaluate(params, r.data(), nullptr));
    double c = 0.0;
    for (double v : r) c += v * v;
    const double tw = o.refine_translation_weight, rw = o.refine_rotation_weight;
    c += tw * tw * (std::pow(p.x - lattice.x, 2) + std::pow(p.y - lattice.y, 2)) +
         rw * rw * std::pow(p.yaw - lattice.yaw, 2);
    return 0.5 * c;
  };
  const double best = cost(refined);
  EXPECT_LT(best, cost(lattice));
  for (const Pose2& step : {Pose2{1e-3, 0, 0}, Pose2{0, 1e-3, 0}, Pose2{0, 0, 2e-4}}) {
    EXPECT_LE(best, cost({refined.x + step.x, refined.y + step.y, refined.yaw + step.yaw}));
    EXPECT_LE(best, cost({refined.x - step.x, refined.y - step.y, refined.yaw - step.yaw}));
  }
  // A thinned scan fits nearly as well.
  o.refine_point_spacing_m = 0.05;
  const Pose2 thinned = CorrelativeScanMatcher(o).Match(map, sb.points_m, guess, true).pose;
  EXPECT_LT(std::hypot(thinned.x - refined.x, thinned.y - refined.y), 0.005);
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

// Odometry along a path: 3% too long and 4 degrees of heading error per metre travelled.
std::vector<Pose2> DriftingOdometry(const std::vector<Pose2>& path) {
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
  return odoms;
}

// Each keyframe's position error against the truth [m], after aligning the first keyframe (the
// map frame starts at odom). Scans were taken every 0.1 s along path, with odometry odoms.
std::vector<double> KeyframeErrors(const Slam& slam, const std::vector<Pose2>& path,
                                   const std::vector<Pose2>& odoms) {
  const std::vector<Pose2> poses = slam.KeyframePoses();
  std::vector<double> errors;
  for (size_t k = 0; k < poses.size(); ++k) {
    const size_t i = static_cast<size_t>(std::lround(slam.keyframes()[k].stamp_s / 0.1));
    const Pose2 est = Compose(Compose(path.front(), Between(odoms.front(), poses[0])),
                              Between(poses[0], poses[k]));
    errors.push_back(std::hypot(est.x - path[i].x, est.y - path[i].y));
  }
  return errors;
}

TEST(Slam, ClosesALoopWithInjectedDrift) {
  const auto world = RingWorld();
  std::mt19937 rng(7);
  const std::vector<Pose2> path = RingPath(0.05, 1.3);
  Slam slam;
  const std::vector<Pose2> odoms = DriftingOdometry(path);
  for (size_t i = 0; i < path.size(); ++i) {
    slam.AddScan(Scan(world, path[i], 0.1 * i, &rng), odoms[i]);
  }
  EXPECT_GE(slam.stats().loop_closures, 1);
  EXPECT_GT(std::hypot(odoms.back().x - path.back().x, odoms.back().y - path.back().y), 0.5);
  double sq = 0.0;
  const std::vector<double> errors = KeyframeErrors(slam, path, odoms);
  for (double e : errors) sq += e * e;
  EXPECT_LT(std::sqrt(sq / errors.size()), 0.05);  // ATE RMSE under 5 cm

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

// The first 28.5 s of a simulator run in worlds/complex.yaml (ground truth, world frame, every
// 0.25 m or 0.25 rad): out through the upper rooms, back along the lower corridor. The rooms
// repeat: from the end of this path the wide loop window holds a chain of the first keyframes
// that matches the scan 3.6 m away (response 0.58, unambiguous in its window) far better than
// at the true pose, where the chain saw little of what the scan sees (0.37).
const std::vector<Pose2> kComplexPath = {
    {0.000, 0.000, -3.142},  {-0.211, 0.018, -2.887}, {-0.467, 0.009, -2.623},
    {-0.731, -0.009, -2.416}, {-0.993, -0.005, -2.228}, {-1.226, 0.098, -1.992},
    {-1.477, 0.141, -1.828}, {-1.728, 0.099, -1.678}, {-1.952, -0.034, -1.487},
    {-2.183, -0.164, -1.277}, {-2.400, -0.249, -1.023}, {-2.552, -0.352, -0.756},
    {-2.679, -0.437, -0.496}, {-2.845, -0.608, -0.239}, {-3.008, -0.489, 0.014},
    {-2.950, -0.675, 0.267}, {-3.032, -0.921, 0.272}, {-3.179, -1.131, 0.051},
    {-3.358, -1.313, -0.211}, {-3.591, -1.413, -0.340}, {-3.849, -1.418, -0.316},
    {-4.113, -1.435, -0.214}, {-4.364, -1.433, -0.109}, {-4.626, -1.458, -0.097},
    {-4.875, -1.418, -0.125}, {-5.112, -1.300, -0.240}, {-5.270, -1.101, -0.429},
    {-5.397, -0.880, -0.644}, {-5.574, -0.676, -0.717}, {-5.753, -0.489, -0.765},
    {-5.982, -0.367, -0.664}, {-6.218, -0.398, -0.400}, {-6.423, -0.456, -0.138},
    {-6.442, -0.496, 0.117}, {-6.192, -0.441, 0.294}, {-5.928, -0.440, 0.289},
    {-5.692, -0.537, 0.147}, {-5.560, -0.756, -0.100}, {-5.515, -1.011, -0.310},
    {-5.566, -1.258, -0.432}, {-5.704, -1.475, -0.416}, {-5.843, -1.702, -0.381},
    {-5.949, -1.954, -0.271}, {-6.033, -2.206, -0.140}, {-6.191, -2.417, -0.073},
    {-6.401, -2.556, 0.065}, {-6.257, -2.772, 0.161}, {-6.006, -2.832, 0.112},
    {-5.746, -2.886, 0.001}, {-5.502, -2.963, -0.074}, {-5.256, -3.064, -0.120},
    {-4.994, -3.101, -0.082}, {-4.736, -3.105, -0.063}, {-4.478, -3.060, -0.153},
    {-4.220, -3.034, -0.267}, {-3.970, -2.975, -0.309}, {-3.716, -2.889, -0.409},
    {-3.453, -2.865, -0.436}, {-3.201, -2.790, -0.358}, {-3.008, -2.724, -0.221},
    {-2.920, -2.668, -0.164}, {-2.917, -2.663, -0.089}, {-2.934, -2.669, -0.023},
    {-2.940, -2.673, 0.002},  {-3.060, -2.590, -0.080}, {-3.321, -2.552, -0.093},
    {-3.671, -2.523, -0.000},
};

// Largest keyframe position error (map frame = the start pose) on kComplexPath.
double MaxErrorOnComplexPath(const SlamOptions& options, SlamStats* stats) {
  const grid::World world = grid::LoadWorld(EXPLORE_SOURCE_DIR "/worlds/complex.yaml");
  const std::vector<Box2> boxes = grid::MergeBlockingCells(world.map, false);
  // The simulator's lidar: 720 beams, 1 cm noise, 4 cm ahead of base_link; exact odometry.
  const Pose2 mount{0.04, 0.0, 0.0};
  SlamOptions o = options;
  o.sensor_pose = mount;
  Slam slam(o);
  std::mt19937 rng(5);
  const Pose2 start = kComplexPath.front();
  std::vector<Pose2> truth;
  for (size_t w = 0; w + 1 < kComplexPath.size(); ++w) {
    const Pose2& a = kComplexPath[w];
    const Pose2 d = Between(a, kComplexPath[w + 1]);
    // About 5 cm or 3 degrees per scan.
    const int steps = std::max(1, static_cast<int>(std::ceil(
                                      std::max(std::hypot(d.x, d.y) / 0.05, std::abs(d.yaw) / 0.05))));
    for (int k = 0; k < steps; ++k) {
      const double f = static_cast<double>(k) / steps;
      const Pose2 p = Compose(a, Pose2{f * d.x, f * d.y, f * d.yaw});
      const double stamp = 0.125 * truth.size();
      truth.push_back(p);
      slam.AddScan(Scan(boxes, p, stamp, &rng, 0.01, 720, mount), Between(start, p));
    }
  }
  double worst = 0.0;
  const std::vector<Pose2> poses = slam.KeyframePoses();
  for (size_t k = 0; k < poses.size(); ++k) {
    const size_t i = static_cast<size_t>(std::lround(slam.keyframes()[k].stamp_s / 0.125));
    const Pose2 rel = Between(start, truth[i]);
    worst = std::max(worst, std::hypot(poses[k].x - rel.x, poses[k].y - rel.y));
  }
  *stats = slam.stats();
  return worst;
}

TEST(Slam, RejectsLoopClosuresThatContradictTheGraph) {
  SlamOptions o;
  SlamStats stats;
  // The failure: without the consistency gate the false match closes a loop and the optimised
  // graph is bent by metres although odometry and scan matching were exact to centimetres.
  // (Found with the running buffer's grid built at every keyframe; extending it instead
  // happens to give that false match a lower response on this path.)
  o.scan_buffer_slack_keyframes = 0;
  o.loop_max_mahalanobis = 0.0;
  const double ungated = MaxErrorOnComplexPath(o, &stats);
  EXPECT_GE(stats.loop_closures, 1);
  EXPECT_GT(ungated, 0.5);
  // With it, the match 3.6 m off a pose the graph knows to about 0.25 m is refused.
  o.loop_max_mahalanobis = SlamOptions{}.loop_max_mahalanobis;
  const double gated = MaxErrorOnComplexPath(o, &stats);
  EXPECT_GE(stats.loop_rejections, 1);
  EXPECT_LT(gated, 0.05);
}

TEST(Slam, AKeyframeOutsideTheNarrowWindowFallsBackToTheWideOne) {
  // Odometry slips 0.25 m sideways once (past the tracking window's reach, inside the
  // sequential window): that keyframe's narrow match is weak or at its edge, the wide one finds
  // the true pose.
  const auto world = RingWorld();
  std::mt19937 rng(3);
  const std::vector<Pose2> path = RingPath(0.05, 0.3);
  const Pose2 slip{0.0, 0.25, 0.0};
  Slam slam;
  int narrow_wide_before = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const Pose2 odom = i < 40 ? path[i] : Compose(path[i], slip);
    if (i == 40) narrow_wide_before = slam.stats().wide_sequential_matches;
    slam.AddScan(Scan(world, path[i], 0.125 * i, &rng), odom);
  }
  EXPECT_GT(slam.stats().wide_sequential_matches, narrow_wide_before);
  EXPECT_LT(static_cast<double>(slam.stats().wide_sequential_matches), 0.2 * slam.stats().keyframes);
  const Pose2 end = slam.CurrentPose();
  EXPECT_LT(std::hypot(end.x - path.back().x, end.y - path.back().y), 0.02);
  EXPECT_LT(std::abs(NormalizeAngle(end.yaw - path.back().yaw)), 0.01);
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

// Near-chain edges into each keyframe, with at most max_chains matched per keyframe, over
// three laps of the ring (keyframes of the third lap lie near chains of the first two).
std::vector<int> NearChainEdgesPerKeyframe(int max_chains) {
  const auto world = RingWorld();
  std::mt19937 rng(5);
  const std::vector<Pose2> path = RingPath(0.1, 3.0);
  SlamOptions options;
  options.link_max_chains = max_chains;
  Slam slam(options);
  for (size_t i = 0; i < path.size(); ++i) {
    slam.AddScan(Scan(world, path[i], 0.1 * i, &rng), path[i]);
  }
  std::vector<int> count(slam.graph().num_nodes(), 0);
  for (const PoseGraphEdge& e : slam.graph().edges()) {
    if (e.type == EdgeType::kNearChain) ++count[std::max(e.from, e.to)];
  }
  return count;
}

TEST(Slam, MatchesAtMostLinkMaxChainsNearChainsPerKeyframe) {
  const std::vector<int> all = NearChainEdgesPerKeyframe(0);
  EXPECT_GE(*std::max_element(all.begin(), all.end()), 2);  // the test has keyframes to cap
  const std::vector<int> capped = NearChainEdgesPerKeyframe(1);
  EXPECT_EQ(*std::max_element(capped.begin(), capped.end()), 1);
}

// Three laps of the ring with drifting odometry and a 2.5 m laser: along the corridors the scans
// see only the side walls, so matching leaves part of the odometry's 3% excess, and the later
// laps meet the first lap's keyframes as near chains. Returns the largest keyframe error
// against the truth (the map frame aligned at the first keyframe).
double MaxErrorOverLapsWithShortLaser(double link_optimize_min_correction_m, SlamStats* stats) {
  const auto world = RingWorld();
  std::mt19937 rng(11);
  const std::vector<Pose2> path = RingPath(0.05, 3.0);
  SlamOptions o;
  o.link_optimize_min_correction_m = link_optimize_min_correction_m;
  Slam slam(o);
  const std::vector<Pose2> odoms = DriftingOdometry(path);
  for (size_t i = 0; i < path.size(); ++i) {
    LaserScan s = Scan(world, path[i], 0.1 * i, &rng);
    for (float& r : s.ranges_m) {
      if (r > 2.5f) r = std::numeric_limits<float>::infinity();
    }
    slam.AddScan(s, odoms[i]);
  }
  *stats = slam.stats();
  const std::vector<double> errors = KeyframeErrors(slam, path, odoms);
  return *std::max_element(errors.begin(), errors.end());
}

// A 40 m corridor, 3.2 m wide, driven from one end with exact odometry: past 10 m (the laser's
// reach) from the end wall nothing fixes the position along it.
double CorridorErrorAlongM(double unconstrained_spread_fraction) {
  const std::vector<Box2> world{{-2.0, 1.6, 42.0, 1.8}, {-2.0, -1.8, 42.0, -1.6},
                                {-1.2, -1.6, -1.0, 1.6}, {40.0, -1.6, 40.2, 1.6}};
  SlamOptions o;
  o.tracking_matcher.unconstrained_spread_fraction = unconstrained_spread_fraction;
  o.sequential_matcher.unconstrained_spread_fraction = unconstrained_spread_fraction;
  Slam slam(o);
  std::mt19937 rng(3);
  Pose2 pose{0.0, 0.2, 0.0};
  for (int i = 0; pose.x < 25.0; ++i, pose.x += 0.0375) {  // 0.3 m/s at 8 Hz
    slam.AddScan(Scan(world, pose, 0.125 * i, &rng, 0.01, 720), pose);
  }
  return slam.CurrentPose().x - (pose.x - 0.0375);
}

TEST(Slam, FollowsOdometryAlongACorridorLongerThanTheLaserReach) {
  // Matching alone, the pose stops where the map's point pattern fits best: metres behind.
  EXPECT_LT(CorridorErrorAlongM(0.0), -5.0);
  EXPECT_LT(std::abs(CorridorErrorAlongM(0.9)), 0.1);
}

TEST(Slam, NearChainCorrectionsOptimiseTheGraph) {
  // Karto's rule: near-chain links wait for a loop to be optimised; one loop closes, and the
  // drift the links measure stays in the estimate (0.29 m).
  SlamStats karto, ours;
  const double karto_error = MaxErrorOverLapsWithShortLaser(0.0, &karto);
  EXPECT_EQ(karto.optimizations, karto.loop_closures);
  EXPECT_GT(karto_error, 0.2);
  // A link that moves its keyframe more than 5 cm optimises at once (0.09 m).
  const double error = MaxErrorOverLapsWithShortLaser(0.05, &ours);
  EXPECT_GT(ours.optimizations, ours.loop_closures);
  EXPECT_LT(error, 0.5 * karto_error);
  EXPECT_LT(error, 0.12);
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
