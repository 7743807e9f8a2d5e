#include "explore/sim/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace explore::sim {
namespace {

// A 6 x 4 m room at 0.05 m/cell with 0.1 m walls, origin at its lower-left corner.
grid::World Room() {
  grid::GridMap m;
  m.width = 120;
  m.height = 80;
  m.resolution_m = 0.05;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, grid::GridMap::kFree);
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      if (x < 2 || y < 2 || x >= m.width - 2 || y >= m.height - 2) {
        m.cells[static_cast<size_t>(y) * m.width + x] = grid::GridMap::kOccupied;
      }
    }
  }
  return grid::MakeWorld(m, {{3.0, 2.0, 0.0}}, "room");
}

SimulatorOptions Quiet() {
  SimulatorOptions o;
  o.robot.lidar.range_noise_stddev_m = 0.0;
  o.odometry = OdometryNoiseOptions{0.0, 0.0, 0.0};
  return o;
}

TEST(Simulator, ScansAtTheLidarRate) {
  Simulator sim(Room(), Quiet());
  EXPECT_EQ(sim.steps_per_scan(), 10);  // 80 Hz physics, 8 Hz lidar
  double last = sim.time_s();
  for (int i = 0; i < 16; ++i) {
    sim.StepToNextScan();
    EXPECT_NEAR(sim.last_scan().stamp_s - last, 0.125, 1e-9);
    last = sim.last_scan().stamp_s;
  }
  EXPECT_NEAR(sim.time_s(), 2.0, 1e-9);
}

TEST(Simulator, ScanSeesTheWallsExactly) {
  Simulator sim(Room(), Quiet());
  const LaserScan& s = sim.last_scan();
  ASSERT_EQ(s.ranges_m.size(), 720u);
  // Laser at x = 3.04, y = 2.0 facing +x; inner wall faces at x = 0.1, 5.9 and y = 0.1, 3.9.
  const int forward = 360, left = 540, back = 0;
  EXPECT_NEAR(s.ranges_m[forward], 5.9 - 3.04, 1e-5);
  EXPECT_NEAR(s.ranges_m[left], 3.9 - 2.0, 1e-5);
  EXPECT_NEAR(s.ranges_m[back], 3.04 - 0.1, 1e-5);
}

TEST(Simulator, ResetPlacesTheRobotAndRefusesWalls) {
  Simulator sim(Room(), Quiet());
  const Pose2 p = sim.Reset(StartMode::kFixed, {1.0, 1.0, 0.5});
  EXPECT_DOUBLE_EQ(sim.ground_truth().x, 1.0);
  EXPECT_DOUBLE_EQ(p.yaw, 0.5);
  EXPECT_DOUBLE_EQ(sim.odom_pose().x, 0.0);
  EXPECT_THROW(sim.Reset(StartMode::kFixed, {0.05, 1.0, 0.0}), ResetError);
  EXPECT_THROW(sim.Reset(StartMode::kFixed, {-5.0, 1.0, 0.0}), ResetError);
  for (int seed = 0; seed < 20; ++seed) {
    const Pose2 r = sim.Reset(StartMode::kRandom, {}, seed);
    EXPECT_TRUE(sim.PoseIsFree(r, 0.2)) << seed;
  }
  // Same seed, same pose.
  const Pose2 a = sim.Reset(StartMode::kRandom, {}, 42);
  const Pose2 b = sim.Reset(StartMode::kRandom, {}, 42);
  EXPECT_DOUBLE_EQ(a.x, b.x);
  EXPECT_DOUBLE_EQ(a.yaw, b.yaw);
}

TEST(Simulator, AccelerationAndVelocityLimits) {
  Simulator sim(Room(), Quiet());
  sim.Reset(StartMode::kFixed, {1.0, 2.0, 0.0});
  sim.SetCommand({5.0, 0.0, 0.0});
  sim.Step();
  EXPECT_NEAR(sim.velocity().vx, 1.6 / 80.0, 1e-12);
  for (int i = 0; i < 80; ++i) {
    sim.SetCommand({5.0, 0.0, 0.0});
    sim.Step();
  }
  EXPECT_DOUBLE_EQ(sim.velocity().vx, 1.0);
}

TEST(Simulator, CommandTimesOut) {
  Simulator sim(Room(), Quiet());
  sim.Reset(StartMode::kFixed, {2.0, 2.0, 0.0});
  sim.SetCommand({0.5, 0.0, 0.0});
  for (int i = 0; i < 200; ++i) sim.Step();  // 2.5 s without a new command
  EXPECT_DOUBLE_EQ(sim.velocity().vx, 0.0);
  EXPECT_LT(sim.ground_truth().x, 2.5);
}

TEST(Simulator, DrivingIntoAWallStopsAndRaisesTheBumper) {
  for (double yaw : {0.0, 0.3, M_PI}) {
    Simulator sim(Room(), Quiet());
    sim.Reset(StartMode::kFixed, {3.0, 2.0, yaw});
    bool bumped = false;
    for (int i = 0; i < 800; ++i) {
      sim.SetCommand({0.8, 0.0, 0.0});
      sim.Step();
      bumped |= sim.bumper().front;
      EXPECT_FALSE(sim.bumper().rear);
      EXPECT_TRUE(sim.PoseIsFree(sim.ground_truth())) << "inside a wall at step " << i;
    }
    EXPECT_TRUE(bumped) << yaw;
    EXPECT_GE(sim.collision_count(), 1);
    // Reversing clears the contact and raises nothing.
    for (int i = 0; i < 20; ++i) {
      sim.SetCommand({-0.3, 0.0, 0.0});
      sim.Step();
    }
    EXPECT_FALSE(sim.bumper().any());
  }
}

TEST(Simulator, ReversingIntoAWallRaisesTheRearBumper) {
  Simulator sim(Room(), Quiet());
  sim.Reset(StartMode::kFixed, {1.0, 2.0, 0.0});
  bool rear = false;
  for (int i = 0; i < 400; ++i) {
    sim.SetCommand({-0.5, 0.0, 0.0});
    sim.Step();
    rear |= sim.bumper().rear;
  }
  EXPECT_TRUE(rear);
  EXPECT_GT(sim.ground_truth().x, 0.1 + 0.11 - 1e-3);
}

TEST(Simulator, OdometryDriftsOnlyWithNoise) {
  SimulatorOptions o = Quiet();
  Simulator exact(Room(), o);
  o.odometry = OdometryNoiseOptions{0.05, 0.05, 0.02};
  Simulator noisy(Room(), o);
  for (Simulator* s : {&exact, &noisy}) {
    s->Reset(StartMode::kFixed, {1.0, 1.0, 0.0});
    for (int i = 0; i < 240; ++i) {
      s->SetCommand({0.6, 0.3, 0.4});
      s->Step();
    }
  }
  const Pose2 rel = Between({1.0, 1.0, 0.0}, exact.ground_truth());
  EXPECT_NEAR(exact.odom_pose().x, rel.x, 1e-9);
  EXPECT_NEAR(exact.odom_pose().yaw, rel.yaw, 1e-9);
  const Pose2 rel_noisy = Between({1.0, 1.0, 0.0}, noisy.ground_truth());
  EXPECT_GT(std::hypot(noisy.odom_pose().x - rel_noisy.x, noisy.odom_pose().y - rel_noisy.y), 1e-4);
}

TEST(Simulator, RejectsRatesThatDoNotDivide) {
  SimulatorOptions o;
  o.physics_rate_hz = 100.0;  // 12.5 steps per 8 Hz scan
  EXPECT_THROW(Simulator(Room(), o), std::invalid_argument);
}

}  // namespace
}  // namespace explore::sim
