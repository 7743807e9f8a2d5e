// Each TEB cost term against values computed by hand from the formula in its header.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "explore/nav/teb/terms/acceleration_term.hpp"
#include "explore/nav/teb/terms/grouped_terms.hpp"
#include "explore/nav/teb/terms/kinematics_term.hpp"
#include "explore/nav/teb/terms/obstacle_term.hpp"
#include "explore/nav/teb/terms/path_term.hpp"
#include "explore/nav/teb/terms/time_term.hpp"
#include "explore/nav/teb/terms/velocity_term.hpp"

namespace explore::nav::teb {
namespace {

// Distance field of a wall along x = 0: d = x at the cell centres, 40 x 10 cells of 0.05 m.
struct WallAtXZero {
  static std::vector<float> Distances() {
    std::vector<float> d(40 * 10);
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < 40; ++x) d[y * 40 + x] = static_cast<float>((x + 0.5) * 0.05);
    return d;
  }
  std::vector<float> data = Distances();
  DistanceField field{data.data(), 40, 10, 0.05, 0.0, 0.0};
};

TEST(TebTerms, Time) {
  const TimeTerm term(4.0);
  const double dt = 0.3;
  double r;
  term(&dt, &r);
  EXPECT_DOUBLE_EQ(r, 0.6);  // sqrt(4) * 0.3
}

TEST(TebTerms, PathDistanceToTheSegment) {
  const PathTerm term(1.0, {0.0, 0.0}, {2.0, 0.0});
  double r[2];
  const double inside[3] = {1.0, 0.5, 0.0};
  term(inside, r);
  EXPECT_DOUBLE_EQ(r[0], 0.0);
  EXPECT_DOUBLE_EQ(r[1], 0.5);
  const double beyond[3] = {3.0, 1.0, 0.0};  // projects onto the end point (2, 0)
  term(beyond, r);
  EXPECT_DOUBLE_EQ(r[0], 1.0);
  EXPECT_DOUBLE_EQ(r[1], 1.0);
}

TEST(TebTerms, VelocityLimitsInTheRobotFrame) {
  TebOptions o;  // max 1.0 m/s, eps 0.05, weight 50
  const VelocityTerm term(o);
  const double sw = std::sqrt(50.0);
  double r[4];
  const double dt = 0.3;
  const double a[3] = {0.0, 0.0, 0.0}, fast[3] = {0.6, 0.0, 0.0};  // vx = 2 m/s
  term(a, fast, &dt, r);
  EXPECT_NEAR(r[0], sw * (2.0 - 0.95), 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[3], sw * (2.0 - 0.95), 1e-6);
  // Facing +y and moving along +y at 1 m/s is forward motion: only the epsilon margin shows.
  const double up[3] = {0.0, 0.0, M_PI / 2}, up2[3] = {0.0, 0.3, M_PI / 2};
  term(up, up2, &dt, r);
  EXPECT_NEAR(r[0], sw * 0.05, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  // Diagonal at 0.8 + 0.8 m/s: each axis within its cap, the overall speed 1.131 m/s is not.
  const double diag[3] = {0.24, 0.24, 0.0};
  term(a, diag, &dt, r);
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[3], sw * (std::sqrt(2.0) * 0.8 - 0.95), 1e-6);
  // Turning 1.2 rad in 0.3 s is 4 rad/s against a 3.1 cap.
  const double turn[3] = {0.0, 0.0, 1.2};
  term(a, turn, &dt, r);
  EXPECT_NEAR(r[2], sw * (4.0 - (3.1 - 0.05)), 1e-9);
}

TEST(TebTerms, Acceleration) {
  TebOptions o;  // acc_lim_x 0.8, weight 5
  const AccelerationTerm term(o);
  const double a[3] = {0, 0, 0}, b[3] = {0.3, 0, 0}, c[3] = {0.9, 0, 0};
  const double dt1 = 0.3, dt2 = 0.3;
  double r[3];
  term(a, b, c, &dt1, &dt2, r);  // 1 m/s then 2 m/s over 0.3 s: 3.333 m/s^2
  EXPECT_NEAR(r[0], std::sqrt(5.0) * (1.0 / 0.3 - 0.75), 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);

  const AccelerationStartTerm start(o, 1.0, 0.0, 0.0);  // already at 1 m/s: no acceleration
  start(a, b, &dt1, r);
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  const AccelerationGoalTerm goal(o);  // stopping from 1 m/s within 0.3 s
  goal(a, b, &dt1, r);
  EXPECT_NEAR(r[0], std::sqrt(5.0) * (1.0 / 0.3 - 0.75), 1e-9);
}

TEST(TebTerms, ObstacleClearanceOfAFootprintCircle) {
  const WallAtXZero wall;
  const DistanceField& field = wall.field;
  // offset 0, radius 0.09, min dist 0.2, inflation 0.5, weights 100 and 0.5, eps 0.05
  const ObstacleTerm term(&field, 0.0, 0.09, 0.2, 0.5, 100.0, 0.5, 0.05);
  const double pose[3] = {0.25, 0.2, 0.0};
  // Clearance = 0.25 - 0.025 (half a cell: field is centre to centre) - 0.09 = 0.135 m.
  EXPECT_NEAR(term.Clearance(pose), 0.135, 1e-6);
  double r[2];
  term(pose, r);
  EXPECT_NEAR(r[0], 10.0 * (0.25 - 0.135), 1e-5);
  EXPECT_NEAR(r[1], std::sqrt(0.5) * (0.7 - 0.135), 1e-5);
  // A circle ahead on the heading: offset 0.1 m along yaw = pi moves it towards the wall.
  const ObstacleTerm ahead(&field, 0.1, 0.09, 0.2, 0.5, 100.0, 0.5, 0.05);
  const double facing_wall[3] = {0.25, 0.2, M_PI};
  EXPECT_NEAR(ahead.Clearance(facing_wall), 0.035, 1e-6);
}

TEST(TebTerms, ObstacleAtTheStepMidpoint) {
  const WallAtXZero wall;
  const DistanceField& field = wall.field;
  const ObstacleMidpointTerm term(ObstacleTerm(&field, 0.0, 0.09, 0.2, 0.5, 100.0, 0.5, 0.05));
  // Poses at x = 0.2 and 0.3: the midpoint x = 0.25 has clearance 0.135 m (see above).
  const double a[3] = {0.2, 0.2, 0.0}, b[3] = {0.3, 0.2, 0.0};
  double r[2];
  term(a, b, r);
  EXPECT_NEAR(r[0], 10.0 * (0.25 - 0.135), 1e-5);
  EXPECT_NEAR(r[1], std::sqrt(0.5) * (0.7 - 0.135), 1e-5);
}

// The groups stack their terms' residuals unchanged, with zeros for the terms left out.
TEST(TebTerms, GroupsStackTheirTermsResiduals) {
  const WallAtXZero wall;
  const DistanceField& field = wall.field;
  const ObstacleTerm front(&field, 0.05, 0.09, 0.2, 0.5, 100.0, 0.5, 0.0);
  const ObstacleTerm back(&field, -0.05, 0.09, 0.2, 0.5, 100.0, 0.5, 0.0);
  const PathTerm path(2.0, {0.0, 0.0}, {2.0, 0.0});
  const double pose[3] = {0.3, 0.2, 0.4};
  double alone[6];
  path(pose, alone);
  front(pose, alone + 2);
  back(pose, alone + 4);
  double grouped[PoseTerms::kResiduals];
  PoseTerms(path, front, back)(pose, grouped);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(grouped[k], alone[k]) << k;
  // Front and back at the same offset are one circle, counted once.
  PoseTerms(path, front, front)(pose, grouped);
  EXPECT_EQ(grouped[2], alone[2]);
  EXPECT_EQ(grouped[3], alone[3]);
  EXPECT_EQ(grouped[4], 0.0);
  EXPECT_EQ(grouped[5], 0.0);

  TebOptions o;
  const TimeTerm time(o.weight_time);
  const VelocityTerm velocity(o);
  const KinematicsTerm kinematics(4.0, 9.0);
  const double a[3] = {0.2, 0.2, 0.0}, b[3] = {0.45, 0.3, 0.5}, dt = 0.2;
  double step[11];
  time(&dt, step);
  velocity(a, b, &dt, step + 1);
  ObstacleMidpointTerm{front}(a, b, step + 5);
  ObstacleMidpointTerm{back}(a, b, step + 7);
  kinematics(a, b, step + 9);
  double all[StepTerms::kResiduals];
  StepTerms(time, velocity, front, back, kinematics, true, true)(a, b, &dt, all);
  for (int k = 0; k < 11; ++k) EXPECT_EQ(all[k], step[k]) << k;
  // The first step (no midpoint), one circle, a holonomic robot: time and velocity only.
  StepTerms(time, velocity, front, front, kinematics, false, false)(a, b, &dt, all);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(all[k], step[k]) << k;
  for (int k = 5; k < 11; ++k) EXPECT_EQ(all[k], 0.0) << k;
  EXPECT_GT(step[5] * step[5] + step[9] * step[9], 0.0);  // the left-out terms were not zero
}

TEST(TebTerms, DifferentialDriveKinematics) {
  const KinematicsTerm term(4.0, 9.0);
  double r[2];
  const double a[3] = {0, 0, 0}, straight[3] = {1, 0, 0}, sideways[3] = {0, 1, 0},
               back[3] = {-1, 0, 0};
  term(a, straight, r);
  EXPECT_DOUBLE_EQ(r[0], 0.0);
  EXPECT_DOUBLE_EQ(r[1], 0.0);
  term(a, sideways, r);  // (cos 0 + cos 0) * 1 - 0 = 2
  EXPECT_DOUBLE_EQ(r[0], 2.0 * 2.0);
  term(a, back, r);
  EXPECT_DOUBLE_EQ(r[1], 3.0);
}

}  // namespace
}  // namespace explore::nav::teb
