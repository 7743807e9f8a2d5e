#include "explore/slam/pose_graph.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <ceres/ceres.h>

namespace explore::slam {
namespace {

template <typename T>
T WrapAngle(const T& a) {
  const T two_pi = T(2.0 * M_PI);
  return a - two_pi * ceres::floor((a + T(M_PI)) / two_pi);
}

// Error of the relative pose of b in a's frame against the measurement, whitened.
struct RelativePoseError {
  Pose2 z;
  Eigen::Matrix3d sqrt_information;

  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    Eigen::Matrix<T, 3, 1> e;
    e(0) = c * dx + s * dy - T(z.x);
    e(1) = -s * dx + c * dy - T(z.y);
    e(2) = WrapAngle(b[2] - a[2] - T(z.yaw));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_information.cast<T>() * e;
    return true;
  }
};

}  // namespace

PoseGraph::PoseGraph(const PoseGraphOptions& options) : options_(options) { Clear(); }

PoseGraph::~PoseGraph() = default;

void PoseGraph::Clear() {
  poses_.clear();
  edges_.clear();
  adjacency_.clear();
  ceres::Problem::Options o;
  problem_ = std::make_unique<ceres::Problem>(o);
  num_optimizations_ = 0;
}

int PoseGraph::AddNode(const Pose2& pose) {
  poses_.push_back({pose.x, pose.y, pose.yaw});
  adjacency_.emplace_back();
  problem_->AddParameterBlock(poses_.back().data(), 3);
  if (poses_.size() == 1) problem_->SetParameterBlockConstant(poses_.back().data());
  return num_nodes() - 1;
}

void PoseGraph::AddEdge(int from, int to, const Pose2& measurement,
                        const Eigen::Matrix3d& covariance, EdgeType type) {
  PoseGraphEdge e;
  e.from = from;
  e.to = to;
  e.measurement = measurement;
  e.covariance = covariance;
  e.type = type;
  // Information = L L^T, so L^T whitens: |L^T e|^2 = e^T Info e.
  const Eigen::Matrix3d information = covariance.inverse();
  e.sqrt_information = Eigen::LLT<Eigen::Matrix3d>(information).matrixL().transpose();
  adjacency_[from].push_back(static_cast<int>(edges_.size()));
  adjacency_[to].push_back(static_cast<int>(edges_.size()));
  edges_.push_back(e);
  ceres::LossFunction* loss = nullptr;
  if (type != EdgeType::kSequential && options_.loop_huber_scale > 0.0) {
    loss = new ceres::HuberLoss(options_.loop_huber_scale);
  }
  problem_->AddResidualBlock(
      new ceres::AutoDiffCostFunction<RelativePoseError, 3, 3, 3>(
          new RelativePoseError{measurement, e.sqrt_information}),
      loss, poses_[from].data(), poses_[to].data());
}

bool PoseGraph::Optimize() {
  if (poses_.size() < 2) return true;
  const std::deque<std::array<double, 3>> before = poses_;
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.max_num_iterations = options_.max_iterations;
  o.function_tolerance = options_.function_tolerance;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(o, problem_.get(), &summary);
  ++num_optimizations_;
  if (!summary.IsSolutionUsable()) {
    // Element-wise: Ceres holds pointers to these arrays.
    std::copy(before.begin(), before.end(), poses_.begin());
    return false;
  }
  for (auto& p : poses_) p[2] = NormalizeAngle(p[2]);
  return true;
}

}  // namespace explore::slam
