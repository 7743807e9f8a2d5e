#include <algorithm>
#include <cmath>

#include "explore/nav/teb/band.hpp"

namespace explore::nav::teb {
namespace {

Pose2 Lerp(const Pose2& a, const Pose2& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
          NormalizeAngle(a.yaw + t * NormalizeAngle(b.yaw - a.yaw))};
}

// Time for a step: its length at speed, or its turn at one rad/s, at least 10 ms.
double StepTime(const Pose2& a, const Pose2& b, double speed_mps) {
  const double d = std::hypot(b.x - a.x, b.y - a.y);
  return std::max({0.01, d / std::max(speed_mps, 1e-3), std::abs(NormalizeAngle(b.yaw - a.yaw))});
}

}  // namespace

double Band::duration_s() const {
  double t = 0.0;
  for (double dt : dts) t += dt;
  return t;
}

Band Band::Straight(const Pose2& start, const Pose2& goal, double dt_ref_s, double speed_mps,
                    int min_samples) {
  return FromPath(start, {}, goal, dt_ref_s, speed_mps, min_samples);
}

Band Band::FromPath(const Pose2& start, const std::vector<Eigen::Vector2d>& path,
                    const Pose2& goal, double dt_ref_s, double speed_mps, int min_samples) {
  // Polyline start -> path -> goal, resampled every speed * dt_ref metres.
  std::vector<Eigen::Vector2d> pts{{start.x, start.y}};
  for (const auto& p : path) pts.push_back(p);
  pts.emplace_back(goal.x, goal.y);
  double total = 0.0;
  for (size_t i = 1; i < pts.size(); ++i) total += (pts[i] - pts[i - 1]).norm();
  const double step = std::max(1e-3, speed_mps * dt_ref_s);
  const int n = std::max(min_samples, static_cast<int>(std::ceil(total / step)) + 1);
  Band band;
  band.poses.reserve(n);
  size_t seg = 1;
  double seg_start = 0.0;
  for (int k = 0; k < n; ++k) {
    const double s = total * k / (n - 1);
    while (seg + 1 < pts.size() && seg_start + (pts[seg] - pts[seg - 1]).norm() < s) {
      seg_start += (pts[seg] - pts[seg - 1]).norm();
      ++seg;
    }
    const double len = (pts[seg] - pts[seg - 1]).norm();
    const double t = len > 1e-9 ? std::clamp((s - seg_start) / len, 0.0, 1.0) : 1.0;
    const Eigen::Vector2d p = pts[seg - 1] + t * (pts[seg] - pts[seg - 1]);
    // Heading turns evenly from the start's to the goal's: a holonomic base need not face
    // its direction of travel, and a differential drive gets it from the kinematics term.
    const double yaw = NormalizeAngle(start.yaw + (static_cast<double>(k) / (n - 1)) *
                                                      NormalizeAngle(goal.yaw - start.yaw));
    band.poses.push_back({p.x(), p.y(), yaw});
  }
  band.poses.front() = start;
  band.poses.back() = goal;
  for (int k = 0; k + 1 < n; ++k) {
    band.dts.push_back(StepTime(band.poses[k], band.poses[k + 1], speed_mps));
  }
  return band;
}

bool Band::Resize(double dt_ref_s, double hysteresis_s, int min_samples, int max_samples) {
  bool changed = false;
  for (size_t i = 0; i < dts.size(); ++i) {
    if (dts[i] > dt_ref_s + hysteresis_s && static_cast<int>(poses.size()) < max_samples) {
      poses.insert(poses.begin() + i + 1, Lerp(poses[i], poses[i + 1], 0.5));
      const double half = 0.5 * dts[i];
      dts[i] = half;
      dts.insert(dts.begin() + i + 1, half);
      changed = true;
      ++i;
    } else if (dts[i] < dt_ref_s - hysteresis_s && static_cast<int>(poses.size()) > min_samples &&
               i + 1 < dts.size()) {
      // Merge this step with the next by dropping the pose between them.
      dts[i] += dts[i + 1];
      dts.erase(dts.begin() + i + 1);
      poses.erase(poses.begin() + i + 1);
      changed = true;
    }
  }
  return changed;
}

void Band::PruneAndStart(const Pose2& robot) {
  if (poses.empty()) return;
  // Only the first half can hold the robot: the band never loops back on itself that far.
  size_t nearest = 0;
  double best = 1e18;
  for (size_t i = 0; i < std::max<size_t>(1, poses.size() / 2); ++i) {
    const double d = std::hypot(poses[i].x - robot.x, poses[i].y - robot.y);
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  if (nearest > 0 && poses.size() - nearest >= 2) {
    poses.erase(poses.begin(), poses.begin() + nearest);
    dts.erase(dts.begin(), dts.begin() + nearest);
  }
  poses.front() = robot;
}

void Band::SetGoal(const Pose2& goal, double speed_mps) {
  if (poses.size() < 2) return;
  poses.back() = goal;
  dts.back() = StepTime(poses[poses.size() - 2], goal, speed_mps);
}

}  // namespace explore::nav::teb
