#pragma once
// The pose graph of keyframes and its optimisation with Ceres.

#include <array>
#include <deque>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "explore/grid/geometry.hpp"

namespace ceres {
class Problem;
}

namespace explore::slam {

struct PoseGraphOptions {
  /// Levenberg-Marquardt iterations per optimisation (each one starts from the last solution).
  int max_iterations = 20;
  /// Huber loss on loop-closure and near-chain edges, in standard deviations of their whitened
  /// error; 0 turns the robust loss off.
  double loop_huber_scale = 1.0;
  /// Relative decrease of the cost that ends an optimisation.
  double function_tolerance = 1e-6;
};

/// What produced an edge.
enum class EdgeType { kSequential, kNearChain, kLoopClosure };

/// A relative-pose constraint: the pose of node `to` in the frame of node `from`.
struct PoseGraphEdge {
  int from = 0;
  int to = 0;
  Pose2 measurement;  ///< metres, radians
  /// Covariance of (x, y, yaw) in the frame of node from: m^2, m rad, rad^2.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  /// Upper-triangular square root of the information matrix of (x, y, yaw): 1/m and 1/rad.
  Eigen::Matrix3d sqrt_information = Eigen::Matrix3d::Identity();
  EdgeType type = EdgeType::kSequential;
};

/// SE(2) pose graph; node 0 is held fixed. The Ceres problem is kept between optimisations and
/// grows with the graph, so each optimisation is a warm start.
class PoseGraph {
 public:
  explicit PoseGraph(const PoseGraphOptions& options = {});
  ~PoseGraph();
  PoseGraph(const PoseGraph&) = delete;
  PoseGraph& operator=(const PoseGraph&) = delete;

  /// Adds a node at pose (world frame, metres, radians) and returns its index.
  int AddNode(const Pose2& pose);
  /// Adds edge with its covariance (metres^2, radians^2) expressed in the frame of node from.
  void AddEdge(int from, int to, const Pose2& measurement, const Eigen::Matrix3d& covariance,
               EdgeType type);
  /// Runs the optimiser from the current estimate; false if Ceres found no usable solution
  /// (the estimate is then left as it was).
  bool Optimize();
  void Clear();

  int num_nodes() const { return static_cast<int>(poses_.size()); }
  Pose2 pose(int i) const { return {poses_[i][0], poses_[i][1], poses_[i][2]}; }
  /// Overwrites the estimate of node i (metres, radians).
  void SetPose(int i, const Pose2& pose) { poses_[i] = {pose.x, pose.y, pose.yaw}; }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  /// Indices of the edges touching node i.
  const std::vector<int>& edges_of(int i) const { return adjacency_[i]; }
  int num_optimizations() const { return num_optimizations_; }

 private:
  PoseGraphOptions options_;
  std::deque<std::array<double, 3>> poses_;  // deque: Ceres keeps pointers into it
  std::vector<PoseGraphEdge> edges_;
  std::vector<std::vector<int>> adjacency_;
  std::unique_ptr<ceres::Problem> problem_;
  int num_optimizations_ = 0;
};

}  // namespace explore::slam
