#include "explore/nav/teb/teb_planner.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "explore/nav/teb/terms/acceleration_term.hpp"
#include "explore/nav/teb/terms/grouped_terms.hpp"

namespace explore::nav::teb {
namespace {

double* Params(Pose2& p) { return &p.x; }  // x, y, yaw are contiguous doubles

// Index of the path segment [i, i + 1] nearest to p, among segments first..last.
size_t NearestSegment(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p,
                      size_t first = 0, size_t last = static_cast<size_t>(-1)) {
  size_t best = first;
  double best_d = 1e18;
  for (size_t i = first; i + 1 < path.size() && i <= last; ++i) {
    const Eigen::Vector2d ab = path[i + 1] - path[i];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 1e-12 ? std::clamp((p - path[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const double d = (p - (path[i] + t * ab)).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

}  // namespace

const char* ToString(TebStatus status) {
  switch (status) {
    case TebStatus::kOk: return "ok";
    case TebStatus::kGoalReached: return "goal_reached";
    case TebStatus::kCollisionAhead: return "collision_ahead";
    case TebStatus::kNoPath: return "no_path";
  }
  return "unknown";
}

TebPlanner::TebPlanner(TebOptions options) : options_(options) {}

double TebPlanner::Clearance(const Pose2& pose, const DistanceField& field) const {
  const double offsets[2] = {options_.footprint_circle_offset_m, -options_.footprint_circle_offset_m};
  double best = 1e18;
  for (double off : offsets) {
    const ObstacleTerm term(&field, off, options_.footprint_circle_radius_m, 0.0, 0.0, 0.0, 0.0, 0.0);
    const double p[3] = {pose.x, pose.y, pose.yaw};
    best = std::min(best, term.Clearance(p));
  }
  return best;
}

std::vector<Eigen::Vector2d> TebPlanner::LocalPath(const Pose2& robot,
                                                   const std::vector<Eigen::Vector2d>& path,
                                                   bool* reaches_goal) const {
  std::vector<Eigen::Vector2d> local;
  *reaches_goal = true;
  if (path.empty()) return local;
  const Eigen::Vector2d r(robot.x, robot.y);
  size_t i = path.size() > 1 ? NearestSegment(path, r) + 1 : 0;
  double travelled = 0.0;
  Eigen::Vector2d last = r;
  for (; i < path.size(); ++i) {
    const double d = (path[i] - last).norm();
    if (travelled + d > options_.horizon_m) {
      // Cut the path at the horizon.
      local.push_back(last + (options_.horizon_m - travelled) / d * (path[i] - last));
      *reaches_goal = false;
      return local;
    }
    travelled += d;
    last = path[i];
    local.push_back(path[i]);
  }
  return local;
}

TebResult TebPlanner::Plan(const Pose2& robot, const Twist2& velocity,
                           const std::vector<Eigen::Vector2d>& path, const Pose2& goal,
                           const DistanceField& field) {
  TebResult result;
  const double goal_dist = std::hypot(goal.x - robot.x, goal.y - robot.y);
  // Arrived means within tolerance and slow enough to stop there: a robot passing the goal at
  // speed would overshoot by its braking distance.
  if (goal_dist <= options_.xy_goal_tolerance_m &&
      std::abs(NormalizeAngle(goal.yaw - robot.yaw)) <= options_.yaw_goal_tolerance_rad &&
      std::hypot(velocity.vx, velocity.vy) <= options_.goal_max_speed_mps) {
    result.status = TebStatus::kGoalReached;
    Reset();
    return result;
  }
  bool reaches_goal = true;
  std::vector<Eigen::Vector2d> local = LocalPath(robot, path, &reaches_goal);
  if (local.empty()) {
    if (path.empty() && goal_dist > options_.horizon_m) {
      result.status = TebStatus::kNoPath;
      return result;
    }
    local.emplace_back(goal.x, goal.y);
  }
  // The local goal: the goal itself, or the horizon point heading along the path.
  Pose2 local_goal = goal;
  if (!reaches_goal) {
    const Eigen::Vector2d end = local.back();
    const Eigen::Vector2d before = local.size() > 1 ? local[local.size() - 2]
                                                    : Eigen::Vector2d(robot.x, robot.y);
    const double heading = std::atan2(end.y() - before.y(), end.x() - before.x());
    local_goal = {end.x(), end.y(), options_.holonomic ? goal.yaw : heading};
  }
  const double speed = std::min(options_.max_speed_mps, options_.max_vel_x_mps);
  const bool warm = band_.size() >= 2 &&
                    std::hypot(band_.poses.back().x - local_goal.x,
                               band_.poses.back().y - local_goal.y) < 0.5;
  if (warm) {
    band_.PruneAndStart(robot);
    band_.SetGoal(local_goal, speed);
  } else {
    std::vector<Eigen::Vector2d> interior(local.begin(), local.end() - 1);
    band_ = Band::FromPath(robot, interior, local_goal, options_.dt_ref_s, speed,
                           options_.min_samples);
  }
  band_.Resize(options_.dt_ref_s, options_.dt_hysteresis_s, options_.min_samples,
               options_.max_samples);

  std::vector<Eigen::Vector2d> guide{{robot.x, robot.y}};
  guide.insert(guide.end(), local.begin(), local.end());
  Optimize(velocity, guide, reaches_goal, field, &result);

  const int check = std::min<int>(options_.collision_check_poses, static_cast<int>(band_.size()));
  for (int i = 1; i < check; ++i) {
    const Pose2& a = band_.poses[i - 1];
    const Pose2& b = band_.poses[i];
    const Pose2 mid{0.5 * (a.x + b.x), 0.5 * (a.y + b.y),
                    NormalizeAngle(a.yaw + 0.5 * NormalizeAngle(b.yaw - a.yaw))};
    if (Clearance(b, field) < 0.0 || Clearance(mid, field) < 0.0) {
      result.status = TebStatus::kCollisionAhead;
      result.cmd = Twist2{};
      return result;
    }
  }
  result.status = TebStatus::kOk;
  result.cmd = CommandFromBand();
  return result;
}

void TebPlanner::Optimize(const Twist2& velocity, const std::vector<Eigen::Vector2d>& guide,
                          bool ends_at_goal, const DistanceField& field, TebResult* result) {
  const auto t0 = std::chrono::steady_clock::now();
  const TebOptions& o = options_;
  ceres::Problem problem;
  const size_t n = band_.size();
  for (size_t i = 0; i < n; ++i) problem.AddParameterBlock(Params(band_.poses[i]), 3);
  problem.SetParameterBlockConstant(Params(band_.poses.front()));
  problem.SetParameterBlockConstant(Params(band_.poses.back()));
  // One circle at each footprint offset (a single circle at the centre when the offset is 0).
  const auto circle = [&](double offset_m) {
    return ObstacleTerm(&field, offset_m, o.footprint_circle_radius_m, o.min_obstacle_dist_m,
                        o.inflation_dist_m, o.weight_obstacle, o.weight_inflation, 0.0);
  };
  const ObstacleTerm front = circle(o.footprint_circle_offset_m);
  const ObstacleTerm back = circle(-o.footprint_circle_offset_m);
  const TimeTerm time(o.weight_time);
  const VelocityTerm velocity_limits(o);
  const KinematicsTerm kinematics(o.weight_kinematics_nh, o.weight_kinematics_forward);
  for (size_t i = 0; i + 1 < n; ++i) {
    problem.AddParameterBlock(&band_.dts[i], 1);
    problem.SetParameterLowerBound(&band_.dts[i], 0, 0.01);
    // Every step but the first, out of the robot's own pose, has the midpoint clearance.
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<StepTerms, StepTerms::kResiduals, 3, 3, 1>(
            new StepTerms(time, velocity_limits, front, back, kinematics, /*midpoint=*/i > 0,
                          /*nonholonomic=*/!o.holonomic)),
        nullptr, Params(band_.poses[i]), Params(band_.poses[i + 1]), &band_.dts[i]);
  }
  // Each pose follows the path near its own share of the progress: pose i, at fraction f of
  // the band's length, looks for its nearest segment only within +-progress_window_m of
  // f * path length. Around a U-turn the globally nearest segment can lie across the wall,
  // and pulling a pose there traps the band on the wrong side.
  std::vector<double> guide_s(guide.size(), 0.0);
  for (size_t k = 1; k < guide.size(); ++k) guide_s[k] = guide_s[k - 1] + (guide[k] - guide[k - 1]).norm();
  std::vector<double> band_s(n, 0.0);
  for (size_t k = 1; k < n; ++k) {
    band_s[k] = band_s[k - 1] + std::hypot(band_.poses[k].x - band_.poses[k - 1].x,
                                           band_.poses[k].y - band_.poses[k - 1].y);
  }
  for (size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector2d p(band_.poses[i].x, band_.poses[i].y);
    size_t s = 0;
    if (guide.size() > 1) {
      const double target = band_s.back() > 1e-9 ? band_s[i] / band_s.back() * guide_s.back() : 0.0;
      size_t first = 0, last = guide.size() - 2;
      while (first < last && guide_s[first + 1] < target - o.progress_window_m) ++first;
      while (last > first && guide_s[last] > target + o.progress_window_m) --last;
      s = NearestSegment(guide, p, first, last);
    }
    const Eigen::Vector2d a = guide[s], b = guide.size() > 1 ? guide[s + 1] : guide[s];
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PoseTerms, PoseTerms::kResiduals, 3>(
            new PoseTerms(PathTerm(o.weight_path, a, b), front, back)),
        nullptr, Params(band_.poses[i]));
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<AccelerationTerm, 3, 3, 3, 3, 1, 1>(new AccelerationTerm(o)),
        nullptr, Params(band_.poses[i - 1]), Params(band_.poses[i]), Params(band_.poses[i + 1]),
        &band_.dts[i - 1], &band_.dts[i]);
  }
  if (n >= 2) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AccelerationStartTerm, 3, 3, 3, 1>(
                                 new AccelerationStartTerm(o, velocity.vx, velocity.vy, velocity.wz)),
                             nullptr, Params(band_.poses[0]), Params(band_.poses[1]), &band_.dts[0]);
    if (ends_at_goal) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<AccelerationGoalTerm, 3, 3, 3, 1>(new AccelerationGoalTerm(o)),
          nullptr, Params(band_.poses[n - 2]), Params(band_.poses[n - 1]), &band_.dts[n - 2]);
    }
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.max_num_iterations = o.max_iterations;
  options.max_solver_time_in_seconds = o.time_budget_s > 0.0 ? o.time_budget_s : 1e9;
  // The hinge penalties make the cost piecewise: small relative steps are normal, not a sign of
  // convergence, so only the iteration and time budgets end the solve.
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.gradient_tolerance = 1e-12;
  // With the dt bounds, Ceres follows each trust-region step with a projected line search. Its
  // default cubic interpolation evaluates the Jacobian at every trial point (31 Jacobian
  // evaluations per 8 iterations); bisection needs costs only (7 Jacobian and about 60 cost
  // evaluations per solve, 0.96 against 1.24 ms), and the benchmark's 20 goals took 25% fewer
  // cycles. Quadratic interpolation reached 16 of 20.
  options.line_search_interpolation_type = ceres::BISECTION;
  // The hinge terms make the cost landscape kinked; a step that raises the cost a little can
  // still lead somewhere better, and rejecting it costs an iteration. Nonmonotonic steps (Ceres
  // keeps the best point seen): p50 0.81 -> 0.76 ms per cycle, and the benchmark's 20 goals in
  // 1437 cycles instead of 1534.
  options.use_nonmonotonic_steps = true;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (Pose2& p : band_.poses) p.yaw = NormalizeAngle(p.yaw);
  result->iterations = static_cast<int>(summary.iterations.size());
  result->final_cost = summary.final_cost;
  result->solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Twist2 TebPlanner::CommandFromBand() const {
  if (band_.size() < 2) return {};
  // Look ahead until control_lookahead_s of band time: a first step that collapsed onto the
  // robot (a flat direction of the time-optimal cost) would otherwise command standstill.
  size_t k = 1;
  double dt = band_.dts[0];
  while (dt < options_.control_lookahead_s && k + 1 < band_.size()) dt += band_.dts[k++];
  dt = std::max(dt, 1e-3);
  const Pose2& a = band_.poses[0];
  const Pose2& b = band_.poses[k];
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  const double dx = b.x - a.x, dy = b.y - a.y;
  Twist2 v{(c * dx + s * dy) / dt, (-s * dx + c * dy) / dt, NormalizeAngle(b.yaw - a.yaw) / dt};
  const TebOptions& o = options_;
  if (!o.holonomic) v.vy = 0.0;
  v.vx = std::clamp(v.vx, -o.max_vel_x_backwards_mps, o.max_vel_x_mps);
  v.vy = std::clamp(v.vy, -o.max_vel_y_mps, o.max_vel_y_mps);
  v.wz = std::clamp(v.wz, -o.max_vel_theta_radps, o.max_vel_theta_radps);
  const double speed = std::hypot(v.vx, v.vy);
  if (speed > o.max_speed_mps) {
    v.vx *= o.max_speed_mps / speed;
    v.vy *= o.max_speed_mps / speed;
  }
  return v;
}

}  // namespace explore::nav::teb
