#include "explore/slam/slam.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "explore/common/scoped_timer.hpp"

namespace explore::slam {
namespace {

Pose2 Inverse(const Pose2& p) { return Between(p, Pose2{}); }

double Distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

CorrelativeScanMatcherOptions DefaultLoopMatcherOptions() {
  CorrelativeScanMatcherOptions o;
  o.search_window_m = 4.0;
  o.search_angle_rad = 0.349;
  o.resolution_m = 0.05;
  o.coarse_factor = 3;
  o.coarse_angle_step_rad = 0.01745;
  o.fine_angle_step_rad = 0.00436;
  o.smear_sigma_m = 0.05;
  o.coarse_point_spacing_m = 0.1;
  o.num_coarse_candidates = 6;
  // The sequential matcher refines loop matches.
  o.refine = false;
  return o;
}

CorrelativeScanMatcherOptions DefaultTrackingMatcherOptions() {
  CorrelativeScanMatcherOptions o;
  o.search_window_m = 0.1;
  o.search_angle_rad = 0.0873;
  // As many as the sequential matcher: with 3, keyframes matched narrow-first drifted along
  // the flat optima of long corridors.
  o.num_coarse_candidates = 6;
  return o;
}

Slam::Slam(const SlamOptions& options)
    : options_(options),
      selector_(options.keyframes),
      sequential_matcher_(options.sequential_matcher),
      loop_matcher_(options.loop_matcher),
      tracking_matcher_(options.tracking_matcher),
      graph_(options.pose_graph),
      occupancy_(options.mapper) {
  if (options.link_max_chains < 0) {
    throw std::invalid_argument("SlamOptions::link_max_chains must be >= 0 (0: every chain)");
  }
}

void Slam::Reset() {
  selector_.Reset();
  graph_.Clear();
  keyframes_.clear();
  local_map_ = CorrelationMap{};
  local_map_newest_ = -1;
  local_map_size_ = 0;
  local_map_stale_ = false;
  map_to_odom_ = Pose2{};
  current_pose_ = Pose2{};
  last_odom_ = Pose2{};
  has_last_odom_ = false;
  last_reference_ = ScanReference{};
  stats_ = SlamStats{};
  occupancy_.Reset();
}

bool Slam::AddScan(double stamp_s, const Pose2& odom_pose, const std::vector<float>& ranges_m,
                   double angle_min_rad, double angle_increment_rad, double range_min_m,
                   double range_max_m) {
  LaserScan scan;
  scan.stamp_s = stamp_s;
  scan.angle_min_rad = angle_min_rad;
  scan.angle_increment_rad = angle_increment_rad;
  scan.range_min_m = range_min_m;
  scan.range_max_m = range_max_m;
  scan.ranges_m = ranges_m;
  return AddScan(scan, odom_pose);
}

bool Slam::AddScan(const LaserScan& scan, const Pose2& odom_pose) {
  ++stats_.scans;
  // Prediction: the latest pose moved by the odometry since its scan.
  const Pose2 prediction = has_last_odom_
                               ? Compose(current_pose_, Between(last_odom_, odom_pose))
                               : Compose(map_to_odom_, odom_pose);
  PointScan points = PreprocessScan(scan, options_.sensor_pose, options_.scan);
  if (static_cast<int>(points.points_m.size()) < options_.min_scan_points) {
    ++stats_.skipped_scans;
    FinishScan(prediction, odom_pose);
    return false;
  }
  if (!selector_.IsKeyframe(odom_pose)) {
    Pose2 pose = prediction;
    if (options_.track_scans && !local_map_.empty()) {
      ScopedTimer timer(&stats_.tracking_s);
      const MatchResult m = tracking_matcher_.Match(local_map_, points.points_m, prediction, true,
                                                    Covariance::kSkip);
      ++stats_.tracked_scans;
      if (m.response >= options_.min_tracking_response) {
        pose = m.pose;
      } else {
        ++stats_.tracking_fallbacks;
      }
    }
    FinishScan(pose, odom_pose);
    return false;
  }
  keyframes_.push_back({scan.stamp_s, odom_pose, std::move(points)});
  const int id = graph_.AddNode(prediction);
  if (id > 0) {
    {
      ScopedTimer timer(&stats_.sequential_s);
      AddSequentialEdge(id, prediction);
    }
    bool corrected = false;
    if (options_.link_near_chains) {
      ScopedTimer timer(&stats_.near_chain_s);
      corrected = LinkNearChains(id);
    }
    bool closed = false;
    if (options_.close_loops) {
      ScopedTimer timer(&stats_.loop_s);
      closed = CloseLoops(id);
    }
    if (closed || corrected) {
      ScopedTimer timer(&stats_.optimize_s);
      graph_.Optimize();
      ++stats_.optimizations;
      local_map_stale_ = true;
    }
  }
  selector_.Accept(odom_pose);
  ++stats_.keyframes;
  {
    ScopedTimer timer(&stats_.local_map_s);
    UpdateLocalMap(id);
  }
  FinishScan(graph_.pose(id), odom_pose);
  return true;
}

void Slam::FinishScan(const Pose2& pose, const Pose2& odom_pose) {
  current_pose_ = pose;
  last_odom_ = odom_pose;
  has_last_odom_ = true;
  map_to_odom_ = Compose(pose, Inverse(odom_pose));
  if (keyframes_.empty()) return;
  const int k = static_cast<int>(keyframes_.size()) - 1;
  last_reference_ = {k, Between(graph_.pose(k), pose)};
}

void Slam::UpdateLocalMap(int id) {
  const std::vector<int> buffer = RunningBuffer(id + 1);
  // The grid holds the buffer of an earlier keyframe and every keyframe since: a superset of
  // this buffer, which is a suffix of the keyframes.
  if (options_.scan_buffer_slack_keyframes > 0 && !local_map_stale_ &&
      local_map_newest_ == id - 1 &&
      local_map_size_ + 1 - static_cast<int>(buffer.size()) <=
          options_.scan_buffer_slack_keyframes &&
      sequential_matcher_.ExtendMap(&local_map_, WorldPoints({id}))) {
    local_map_newest_ = id;
    ++local_map_size_;
    return;
  }
  const Pose2& p = graph_.pose(id);
  const double reach = sequential_matcher_.MatchReach(options_.scan.max_range_m);
  const Eigen::Vector2d c(p.x, p.y);
  local_map_ = sequential_matcher_.BuildMap(WorldPoints(buffer),
                                            c - Eigen::Vector2d::Constant(reach),
                                            c + Eigen::Vector2d::Constant(reach),
                                            options_.scan_buffer_margin_m);
  local_map_newest_ = id;
  local_map_size_ = static_cast<int>(buffer.size());
  local_map_stale_ = false;
  ++stats_.local_map_builds;
}

std::vector<int> Slam::RunningBuffer(int id) const {
  std::vector<int> ids;
  double travelled = 0.0;
  for (int k = id - 1; k >= 0 && static_cast<int>(ids.size()) < options_.scan_buffer_size; --k) {
    if (!ids.empty()) travelled += Distance(graph_.pose(k), graph_.pose(ids.back()));
    if (travelled > options_.scan_buffer_distance_m) break;
    ids.push_back(k);
  }
  return ids;
}

std::vector<Eigen::Vector2f> Slam::WorldPoints(const std::vector<int>& ids) const {
  std::vector<Eigen::Vector2f> out;
  for (int k : ids) {
    const std::vector<Eigen::Vector2f> p = TransformPoints(keyframes_[k].scan.points_m, graph_.pose(k));
    out.insert(out.end(), p.begin(), p.end());
  }
  return out;
}

int Slam::ClosestNode(const std::vector<int>& ids, const Pose2& pose) const {
  int best = ids.front();
  for (int k : ids) {
    if (Distance(graph_.pose(k), pose) < Distance(graph_.pose(best), pose)) best = k;
  }
  return best;
}

void Slam::AddMatchEdge(int from, int to, const Pose2& to_pose, const Eigen::Matrix3d& world_cov,
                        EdgeType type) {
  // The match's covariance is in the world frame; the edge's in the frame of `from`.
  const double yaw = graph_.pose(from).yaw;
  Eigen::Matrix3d j = Eigen::Matrix3d::Identity();
  j.topLeftCorner<2, 2>() << std::cos(yaw), std::sin(yaw), -std::sin(yaw), std::cos(yaw);
  graph_.AddEdge(from, to, Between(graph_.pose(from), to_pose), j * world_cov * j.transpose(),
                 type);
}

void Slam::AddSequentialEdge(int id, const Pose2& guess) {
  // The cached grid of the running buffer as it was after the previous keyframe.
  const std::vector<Eigen::Vector2f>& points = keyframes_[id].scan.points_m;
  bool wide = true;
  const MatchResult m =
      options_.sequential_narrow_first
          ? MatchNarrowFirst(local_map_, points, guess, true, options_.min_tracking_response,
                             &wide)
          : sequential_matcher_.Match(local_map_, points, guess, true);
  if (wide) ++stats_.wide_sequential_matches;
  stats_.last_response = m.response;
  const int prev = id - 1;
  if (m.response >= options_.min_sequential_response) {
    graph_.SetPose(id, m.pose);
    AddMatchEdge(prev, id, m.pose, m.covariance, EdgeType::kSequential);
    return;
  }
  ++stats_.odometry_fallbacks;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = cov(1, 1) = std::pow(options_.odometry_translation_stddev_m, 2);
  cov(2, 2) = std::pow(options_.odometry_rotation_stddev_rad, 2);
  graph_.AddEdge(prev, id, Between(graph_.pose(prev), guess), cov, EdgeType::kSequential);
}

MatchResult Slam::MatchNarrowFirst(const CorrelationMap& map,
                                   const std::vector<Eigen::Vector2f>& points,
                                   const Pose2& guess, bool penalize, double min_response,
                                   bool* wide) const {
  const MatchResult narrow = tracking_matcher_.Match(map, points, guess, penalize);
  const bool settled = narrow.response >= min_response && !narrow.at_window_edge;
  if (wide != nullptr) *wide = !settled;
  return settled ? narrow : sequential_matcher_.Match(map, points, guess, penalize);
}

std::vector<char> Slam::NearLinkedNodes(int id, double max_distance_m) const {
  std::vector<char> seen(graph_.num_nodes(), 0);
  const Pose2 centre = graph_.pose(id);
  std::deque<int> queue{id};
  seen[id] = 1;
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop_front();
    for (int e : graph_.edges_of(u)) {
      const PoseGraphEdge& edge = graph_.edges()[e];
      const int v = edge.from == u ? edge.to : edge.from;
      if (seen[v] || Distance(graph_.pose(v), centre) > max_distance_m) continue;
      seen[v] = 1;
      queue.push_back(v);
    }
  }
  return seen;
}

bool Slam::LinkNearChains(int id) {
  const Pose2 pose = graph_.pose(id);
  const double d_max = options_.link_max_distance_m;
  const std::vector<char> near = NearLinkedNodes(id, d_max);
  std::vector<char> excluded(id + 1, 0);
  for (int k : RunningBuffer(id)) excluded[k] = 1;
  excluded[id] = 1;
  std::vector<char> done(id + 1, 0);
  auto usable = [&](int k) {
    return !excluded[k] && !done[k] && Distance(graph_.pose(k), pose) <= d_max;
  };
  // (distance of the chain's nearest keyframe, chain): when link_max_chains cuts, the nearest
  // are kept; otherwise all are matched in trajectory order, as Karto.
  std::vector<std::pair<double, std::vector<int>>> chains;
  for (int n = 0; n < id; ++n) {
    if (!near[n] || !usable(n)) continue;
    // The chain grows from a linked keyframe along the trajectory while it stays near.
    int lo = n, hi = n;
    while (lo - 1 >= 0 && usable(lo - 1)) --lo;
    while (hi + 1 < id && usable(hi + 1)) ++hi;
    std::vector<int> chain;
    double nearest_m = d_max;
    for (int k = lo; k <= hi; ++k) {
      chain.push_back(k);
      done[k] = 1;
      nearest_m = std::min(nearest_m, Distance(graph_.pose(k), pose));
    }
    if (static_cast<int>(chain.size()) < options_.link_min_chain_size) continue;
    chains.emplace_back(nearest_m, std::move(chain));
  }
  if (options_.link_max_chains > 0 &&
      chains.size() > static_cast<size_t>(options_.link_max_chains)) {
    std::stable_sort(chains.begin(), chains.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    chains.resize(options_.link_max_chains);
  }
  bool corrected = false;
  for (const auto& entry : chains) {
    const std::vector<int>& chain = entry.second;
    ++stats_.near_chain_attempts;
    // The graph already links the chain nearby, so the offset is small: the narrow window, and
    // the wide one only when the narrow optimum lies at its edge.
    const std::vector<Eigen::Vector2f>& points = keyframes_[id].scan.points_m;
    const CorrelationMap map = sequential_matcher_.BuildMapFor(WorldPoints(chain), points, pose);
    const MatchResult m = MatchNarrowFirst(map, points, pose, false, 0.0, nullptr);
    if (m.response < options_.link_min_response) continue;
    AddMatchEdge(ClosestNode(chain, m.pose), id, m.pose, m.covariance, EdgeType::kNearChain);
    ++stats_.near_chain_links;
    corrected = corrected || (options_.link_optimize_min_correction_m > 0.0 &&
                              Distance(m.pose, pose) > options_.link_optimize_min_correction_m);
  }
  return corrected;
}

bool Slam::CloseLoops(int id) {
  const Pose2 pose = graph_.pose(id);
  const double d_max = options_.loop_search_max_distance_m;
  const std::vector<char> near = NearLinkedNodes(id, d_max);
  // Chains: runs of consecutive keyframes near the pose that the graph does not reach nearby.
  std::vector<std::vector<int>> chains;
  std::vector<int> run;
  for (int k = 0; k <= id; ++k) {
    const bool candidate = k < id && !near[k] && Distance(graph_.pose(k), pose) <= d_max;
    if (candidate) {
      run.push_back(k);
      continue;
    }
    if (static_cast<int>(run.size()) >= options_.loop_min_chain_size) chains.push_back(run);
    run.clear();
  }
  bool closed = false;
  const std::vector<Eigen::Vector2f>& scan = keyframes_[id].scan.points_m;
  for (const std::vector<int>& chain : chains) {
    ++stats_.loop_attempts;
    const std::vector<Eigen::Vector2f> map = WorldPoints(chain);
    const MatchResult coarse = loop_matcher_.Match(map, scan, pose, false, Covariance::kSkip);
    if (coarse.response < options_.loop_min_response_coarse) continue;
    const double max_var =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(coarse.coarse_covariance).eigenvalues().maxCoeff();
    if (std::sqrt(max_var) > options_.loop_max_position_stddev_coarse_m) continue;
    const MatchResult fine = sequential_matcher_.Match(map, scan, coarse.pose, false);
    if (fine.response < options_.loop_min_response_fine) continue;
    const int anchor = ClosestNode(chain, fine.pose);
    if (options_.loop_max_mahalanobis > 0.0) {
      // The correction the match asks for, against what the graph allows between the chain
      // and this keyframe.
      const Eigen::Vector3d v(fine.pose.x - pose.x, fine.pose.y - pose.y,
                              NormalizeAngle(fine.pose.yaw - pose.yaw));
      const Eigen::Matrix3d s = RelativeCovariance(anchor, id) + fine.covariance;
      const double d2 = v.dot(s.ldlt().solve(v));
      if (!(d2 <= options_.loop_max_mahalanobis * options_.loop_max_mahalanobis)) {
        ++stats_.loop_rejections;
        continue;
      }
    }
    AddMatchEdge(anchor, id, fine.pose, fine.covariance, EdgeType::kLoopClosure);
    ++stats_.loop_closures;
    closed = true;
  }
  return closed;
}

Eigen::Matrix3d Slam::RelativeCovariance(int from, int to) const {
  // Dijkstra on the trace of the propagated covariance (m^2 + rad^2): the loop and near-chain
  // edges the graph already holds shorten the path, so revisited places keep a tight gate;
  // ignoring the other paths overstates the uncertainty, a gate on the safe side. Through an edge with residual
  // r(a, b) = [R_a^T (b - a) - z_xy, b_yaw - a_yaw - z_yaw] and covariance C (a's frame), the
  // far node's covariance is J S J^T + D^-1 C D^-T, D = dr/d(far), J = -D^-1 dr/d(near).
  const int n = graph_.num_nodes();
  std::vector<Eigen::Matrix3d> cov(n, Eigen::Matrix3d::Zero());
  std::vector<double> cost(n, std::numeric_limits<double>::infinity());
  std::vector<char> done(n, 0);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  cost[from] = 0.0;
  queue.push({0.0, from});
  while (!queue.empty()) {
    const int u = queue.top().second;
    queue.pop();
    if (done[u]) continue;
    done[u] = 1;
    if (u == to) break;
    for (int k : graph_.edges_of(u)) {
      const PoseGraphEdge& e = graph_.edges()[k];
      const int v = e.from == u ? e.to : e.from;
      if (done[v]) continue;
      const Pose2 a = graph_.pose(e.from), b = graph_.pose(e.to);
      const double c = std::cos(a.yaw), s = std::sin(a.yaw);
      const double dx = b.x - a.x, dy = b.y - a.y;
      Eigen::Matrix3d da, db;
      da << -c, -s, -s * dx + c * dy, s, -c, -c * dx - s * dy, 0.0, 0.0, -1.0;
      db << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
      const Eigen::Matrix3d& d_far = e.from == u ? db : da;
      const Eigen::Matrix3d& d_near = e.from == u ? da : db;
      const Eigen::Matrix3d d_inv = d_far.inverse();
      const Eigen::Matrix3d j = -d_inv * d_near;
      const Eigen::Matrix3d p =
          j * cov[u] * j.transpose() + d_inv * e.covariance * d_inv.transpose();
      const double t = p.trace();
      if (t < cost[v]) {
        cost[v] = t;
        cov[v] = p;
        queue.push({t, v});
      }
    }
  }
  return cov[to];
}

std::vector<Pose2> Slam::KeyframePoses() const {
  std::vector<Pose2> poses(graph_.num_nodes());
  for (int i = 0; i < graph_.num_nodes(); ++i) poses[i] = graph_.pose(i);
  return poses;
}

grid::GridMap Slam::BuildMap(double resolution_m) const {
  std::vector<const PointScan*> scans;
  scans.reserve(keyframes_.size());
  for (const Keyframe& k : keyframes_) scans.push_back(&k.scan);
  return occupancy_.Build(KeyframePoses(), scans, resolution_m);
}

}  // namespace explore::slam
