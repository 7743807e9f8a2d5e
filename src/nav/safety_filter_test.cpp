#include "explore/nav/safety_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace explore::nav {
namespace {

// A filter with fresh inputs at t = 0 and a wall `wall_x_m` ahead (points along x = wall_x_m).
SafetyFilter Fresh(SafetyOptions o = {}, double wall_x_m = 100.0) {
  SafetyFilter f(o);
  std::vector<Eigen::Vector2d> wall;
  for (double y = -1.0; y <= 1.0; y += 0.02) wall.emplace_back(wall_x_m, y);
  f.SetScan(wall, 0.0);
  f.SetOdom(0.0);
  f.SetTf(0.0);
  return f;
}

TEST(SafetyFilter, CapsVelocitiesAndTheOverallSpeed) {
  SafetyOptions o;
  o.acc_lim_x_mps2 = o.acc_lim_y_mps2 = o.acc_lim_theta_radps2 = 1e6;  // no rate limit here
  SafetyFilter f = Fresh(o);
  f.SetCommand({2.0, 2.0, 5.0}, 0.0);
  const Twist2 out = f.Update(0.01, 0.05);
  // Per-axis caps give (0.5, 0.5); the overall cap scales that to |v| = 0.5.
  EXPECT_NEAR(out.vx, 0.5 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(out.vy, 0.5 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(out.wz, 1.5, 1e-9);
  EXPECT_EQ(f.state(), SafetyState::kOk);
}

TEST(SafetyFilter, LimitsAccelerationPerAxis) {
  SafetyFilter f = Fresh();
  f.SetCommand({0.5, -0.5, 1.0}, 0.0);
  const Twist2 out = f.Update(0.01, 0.1);
  EXPECT_NEAR(out.vx, 0.08, 1e-9);   // 0.8 m/s^2 x 0.1 s
  EXPECT_NEAR(out.vy, -0.07, 1e-9);  // 0.7 m/s^2
  EXPECT_NEAR(out.wz, 0.13, 1e-9);   // 1.3 rad/s^2
}

TEST(SafetyFilter, SpeedCapKeepsAnEstopWithinItsDistance) {
  SafetyOptions o;
  o.max_speed_mps = o.max_vel_x_mps = 5.0;
  const SafetyFilter f(o);
  const double v = f.estop_speed_cap_mps();
  // v T + v^2 / 2a = d exactly: 0.05 v + v^2 / 3.2 = 0.15.
  EXPECT_NEAR(v * o.period_s + v * v / (2 * o.base_decel_mps2), o.estop_stop_distance_m, 1e-12);
  EXPECT_NEAR(v, 0.6174, 1e-4);
}

TEST(SafetyFilter, EstopLatchesUntilCleared) {
  SafetyFilter f = Fresh();
  f.SetCommand({0.3, 0.0, 0.0}, 0.0);
  for (int i = 0; i < 20; ++i) f.Update(0.01, 0.05);
  f.RaiseEstop();
  Twist2 out = f.Update(0.02, 0.05);
  EXPECT_EQ(out.vx, 0.0);
  EXPECT_EQ(f.state(), SafetyState::kEstop);
  f.SetCommand({0.3, 0.0, 0.0}, 0.03);  // new commands do not release it
  out = f.Update(0.04, 0.05);
  EXPECT_EQ(out.vx, 0.0);
  f.ClearEstop();
  out = f.Update(0.05, 0.05);
  EXPECT_GT(out.vx, 0.0);
}

TEST(SafetyFilter, StaleInputsStopTheRobot) {
  struct Case {
    SafetyState expected;
    double scan_s, odom_s, tf_s, cmd_s;
  };
  // At now = 1.0 s with timeouts of 0.5 s, one input is 0.6 s old in each case.
  for (const Case& c : {Case{SafetyState::kStaleScan, 0.4, 1.0, 1.0, 1.0},
                        Case{SafetyState::kStaleOdom, 1.0, 0.4, 1.0, 1.0},
                        Case{SafetyState::kStaleTf, 1.0, 1.0, 0.4, 1.0},
                        Case{SafetyState::kNoCommand, 1.0, 1.0, 1.0, 0.4},
                        Case{SafetyState::kOk, 0.6, 0.6, 0.6, 0.6}}) {
    SafetyFilter f = Fresh();
    f.SetScan({{100.0, 0.0}}, c.scan_s);
    f.SetOdom(c.odom_s);
    f.SetTf(c.tf_s);
    f.SetCommand({0.3, 0.0, 0.0}, c.cmd_s);
    const Twist2 out = f.Update(1.0, 0.05);
    EXPECT_EQ(f.state(), c.expected) << ToString(c.expected);
    EXPECT_EQ(out.vx > 0.0, c.expected == SafetyState::kOk) << ToString(c.expected);
  }
}

TEST(SafetyFilter, SlowsDownLinearlyTowardsAWall) {
  SafetyOptions o;
  o.acc_lim_x_mps2 = o.acc_lim_y_mps2 = o.acc_lim_theta_radps2 = 1e6;
  // Wall at x = 0.46 m: 0.35 m from the hull's front (0.11 m), halfway between the stop (0.15)
  // and slow-down (0.55) distances.
  o.slowdown_distance_m = 0.55;
  SafetyFilter f = Fresh(o, 0.46);
  EXPECT_NEAR(f.Clearance(1.0, 0.0), 0.35, 1e-9);
  f.SetCommand({0.5, 0.0, 0.0}, 0.0);
  Twist2 out = f.Update(0.01, 0.05);
  EXPECT_NEAR(out.vx, 0.25, 1e-9);
  EXPECT_EQ(f.state(), SafetyState::kSlowed);
  // Away from the wall, and sideways past it, nothing is in the way.
  f.SetCommand({-0.5, 0.0, 0.0}, 0.0);
  EXPECT_NEAR(f.Update(0.02, 0.05).vx, -0.5, 1e-9);
  EXPECT_TRUE(std::isinf(f.Clearance(0.0, 1.0)) || f.Clearance(0.0, 1.0) > 0.5);
  // Inside the stop distance: no translation towards it, turning still allowed.
  SafetyFilter g = Fresh(o, 0.2);
  g.SetCommand({0.5, 0.0, 1.0}, 0.0);
  out = g.Update(0.01, 0.05);
  EXPECT_EQ(out.vx, 0.0);
  EXPECT_NEAR(out.wz, 1.0, 1e-9);
}

TEST(SafetyFilter, RefusesBadOptions) {
  SafetyOptions o;
  o.slowdown_distance_m = o.stop_distance_m;
  EXPECT_THROW(SafetyFilter{o}, std::invalid_argument);
  o = SafetyOptions{};
  o.base_decel_mps2 = 0.0;
  EXPECT_THROW(SafetyFilter{o}, std::invalid_argument);
}

}  // namespace
}  // namespace explore::nav
