#include "explore/env/explore_env.hpp"

#include <gtest/gtest.h>

namespace explore::env {
namespace {

// A 6 x 4 m room at 0.05 m with 0.1 m walls and an inner wall with a 1 m door at x = 3 m.
grid::World Rooms() {
  grid::GridMap m;
  m.width = 120;
  m.height = 80;
  m.resolution_m = 0.05;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, grid::GridMap::kFree);
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      const bool wall = x < 2 || y < 2 || x >= m.width - 2 || y >= m.height - 2;
      const bool inner = (x == 60 || x == 61) && !(y >= 30 && y < 50);
      if (wall || inner) m.cells[static_cast<size_t>(y) * m.width + x] = grid::GridMap::kOccupied;
    }
  }
  return grid::MakeWorld(m, {{1.5, 2.0, 0.0}}, "rooms");
}

TEST(ExploreEnv, ResetMapsAndNavigateReachesTheOtherRoom) {
  ExploreEnv env(Rooms(), ExploreEnvOptions{});
  const Pose2 start = env.Reset(sim::StartMode::kWorldDefault, {}, 0);
  EXPECT_NEAR(start.x, 1.5, 1e-9);
  EXPECT_GT(env.map().width, 0);  // the first scan's map
  // The map frame starts at the robot; the scans of the 1.5 s it then stands (as explore_nav
  // holds sim time until the first goal) move the estimate by well under a centimetre.
  EXPECT_NEAR(env.pose().x, 0.0, 0.01);
  EXPECT_GE(env.time_s(), 1.5);
  // The other room's centre, in the map frame (= world minus the start here: yaw 0).
  const NavOutcome out = env.Navigate({3.0, 0.0, 0.0});
  EXPECT_EQ(out.status, "succeeded") << out.reason;
  EXPECT_NEAR(env.simulator().ground_truth().x, 4.5, 0.25);
  EXPECT_NEAR(env.simulator().ground_truth().y, 2.0, 0.25);
  EXPECT_GT(out.length_m, 2.9);
  EXPECT_LT(out.length_m, 4.0);
  EXPECT_GT(out.duration_s, 3.0);
  EXPECT_EQ(env.simulator().collision_count(), 0);
  EXPECT_GT(env.stats().maps, 1);
}

TEST(ExploreEnv, SameSeedSameEpisode) {
  auto run = [] {
    ExploreEnv env(Rooms(), ExploreEnvOptions{});
    env.Reset(sim::StartMode::kRandom, {}, 7);
    const NavOutcome out = env.Navigate({1.0, 0.5, 0.0});
    return std::make_pair(out.length_m, env.simulator().ground_truth());
  };
  const auto a = run(), b = run();
  EXPECT_DOUBLE_EQ(a.first, b.first);
  EXPECT_DOUBLE_EQ(a.second.x, b.second.x);
  EXPECT_DOUBLE_EQ(a.second.yaw, b.second.yaw);
}

TEST(ExploreEnv, AGoalInsideAWallEndsAsAFailureNotACollision) {
  ExploreEnv env(Rooms(), ExploreEnvOptions{});
  env.Reset(sim::StartMode::kWorldDefault, {}, 0);
  const NavOutcome out = env.Navigate({20.0, 20.0, 0.0});  // far outside the map and padding
  EXPECT_EQ(out.status, "failed");
  EXPECT_NE(out.reason.find("ABORTED"), std::string::npos);
}

}  // namespace
}  // namespace explore::env
