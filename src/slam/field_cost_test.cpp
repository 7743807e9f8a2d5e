#include "explore/slam/field_cost.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <ceres/cubic_interpolation.h>

namespace explore::slam {
namespace {

constexpr double kRes = 0.05;  // [m]

// Residuals and Jacobian of cost at pose (x, y, yaw).
void Evaluate(const FieldCost& cost, const double* pose, std::vector<double>* r,
              std::vector<double>* j) {
  const double* params[] = {pose};
  r->assign(cost.num_residuals(), 0.0);
  j->assign(3 * cost.num_residuals(), 0.0);
  double* jac[] = {j->data()};
  ASSERT_TRUE(cost.Evaluate(params, r->data(), jac));
}

TEST(FieldCost, LinearRampGivesHandComputedValues) {
  // v = 5 per column: the cubic interpolation reproduces a linear function exactly.
  const int w = 40, h = 40;
  std::vector<uint8_t> cells(w * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) cells[y * w + x] = static_cast<uint8_t>(5 * x);
  }
  const FieldCost::Interpolator interpolator(cells.data(), w, h);
  const std::vector<Eigen::Vector2f> points = {{0.5f, 0.25f}};
  const double weight = 2.0;
  const FieldCost cost(&interpolator, &points, 0.0, 0.0, 1.0 / kRes, weight);
  const double pose[3] = {0.3, 0.4, 0.0};
  std::vector<double> r, j;
  Evaluate(cost, pose, &r, &j);
  // x = 0.8 m: col = 0.8 / 0.05 - 0.5 = 15.5, v = 77.5.
  EXPECT_NEAR(r[0], weight * (1.0 - 77.5 / 255.0), 1e-9);
  const double dr_dx = -weight / 255.0 * 5.0 / kRes;
  EXPECT_NEAR(j[0], dr_dx, 1e-9);
  EXPECT_NEAR(j[1], 0.0, 1e-9);
  EXPECT_NEAR(j[2], dr_dx * -0.25, 1e-9);  // dx/dyaw = -p_y at yaw 0
}

TEST(FieldCost, JacobianMatchesCentralDifferences) {
  std::vector<Eigen::Vector2f> map;
  for (int i = 0; i < 60; ++i) {
    map.emplace_back(0.02f * i, 0.7f);
    map.emplace_back(1.1f, 0.02f * i);
  }
  const LikelihoodGrid lg =
      LikelihoodGrid::Build(map, Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(2.0, 2.0), 0.02, 0.03);
  const FieldCost::Interpolator interpolator(lg.cells().data(), lg.width(), lg.height());
  const std::vector<Eigen::Vector2f> points = {{0.3f, 0.61f}, {0.95f, 0.2f}, {1.05f, 0.45f}};
  const FieldCost cost(&interpolator, &points, lg.origin_m().x(), lg.origin_m().y(),
                       1.0 / lg.resolution_m(), 0.7);
  const double pose[3] = {0.031, 0.047, 0.021};
  std::vector<double> r, j;
  Evaluate(cost, pose, &r, &j);
  const double step[3] = {1e-6, 1e-6, 1e-6};
  for (int k = 0; k < 3; ++k) {
    double plus[3] = {pose[0], pose[1], pose[2]}, minus[3] = {pose[0], pose[1], pose[2]};
    plus[k] += step[k];
    minus[k] -= step[k];
    std::vector<double> rp, rm, unused;
    Evaluate(cost, plus, &rp, &unused);
    Evaluate(cost, minus, &rm, &unused);
    for (size_t i = 0; i < points.size(); ++i) {
      const double numeric = (rp[i] - rm[i]) / (2.0 * step[k]);
      EXPECT_NEAR(j[3 * i + k], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
          << "point " << i << " parameter " << k;
    }
  }
  EXPECT_GT(std::abs(j[0]) + std::abs(j[4]), 0.05);  // the points sit on slopes of the smear
}

TEST(BicubicGrid, EqualsCeresBiCubicInterpolatorToTheBit) {
  // Inside, at the edges and outside (clamped), on a grid of random bytes.
  const int w = 13, h = 9;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<uint8_t> cells(w * h);
  for (uint8_t& v : cells) v = static_cast<uint8_t>(byte(rng));
  const ceres::Grid2D<uint8_t, 1> grid(cells.data(), 0, h, 0, w);
  const ceres::BiCubicInterpolator<ceres::Grid2D<uint8_t, 1>> reference(grid);
  const BicubicGrid ours(cells.data(), w, h);
  std::uniform_real_distribution<double> ur(-2.0, h + 1.0), uc(-2.0, w + 1.0);
  for (int i = 0; i < 2000; ++i) {
    const double r = ur(rng), c = uc(rng);
    double f0, dr0, dc0, f1, dr1, dc1;
    reference.Evaluate(r, c, &f0, &dr0, &dc0);
    ours.Evaluate(r, c, &f1, &dr1, &dc1);
    EXPECT_EQ(f1, f0) << r << ", " << c;
    EXPECT_EQ(dr1, dr0) << r << ", " << c;
    EXPECT_EQ(dc1, dc0) << r << ", " << c;
  }
}

}  // namespace
}  // namespace explore::slam
