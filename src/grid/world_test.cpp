#include "explore/grid/world.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace explore::grid {
namespace {

namespace fs = std::filesystem;

class WorldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("explore_world_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A 4x3 binary PGM: a wall row on top, free below (row 0 of the image is the top).
  std::string WritePgm(const std::string& name, const std::vector<uint8_t>& pixels, int w, int h) {
    const fs::path p = dir_ / name;
    std::ofstream out(p, std::ios::binary);
    out << "P5\n# test\n" << w << " " << h << "\n255\n";
    out.write(reinterpret_cast<const char*>(pixels.data()), static_cast<std::streamsize>(pixels.size()));
    return p.string();
  }
  std::string WriteYaml(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  std::string ErrorOf(const std::string& yaml) {
    try {
      LoadWorld(yaml);
    } catch (const WorldError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(WorldTest, LoadsMapServerYamlAndExploreBlock) {
  WritePgm("m.pgm", {0, 0, 0, 0, 254, 254, 254, 254, 205, 205, 254, 254}, 4, 3);
  const std::string yaml = WriteYaml("w.yaml",
      "image: m.pgm\nresolution: 0.5\norigin: [-1.0, -0.5, 0.0]\nnegate: 0\n"
      "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
      "explore:\n  start_poses: [[0.6, 0.1, 1.57]]\n  completion_ratio: 0.9\n  step_limit: 30\n");
  const World w = LoadWorld(yaml);
  EXPECT_EQ(w.map.width, 4);
  EXPECT_EQ(w.map.height, 3);
  // Image top row -> highest map row.
  EXPECT_EQ(w.map.at(0, 2), GridMap::kOccupied);
  EXPECT_EQ(w.map.at(0, 1), GridMap::kFree);
  EXPECT_EQ(w.map.at(0, 0), GridMap::kUnknown);
  EXPECT_EQ(w.map.at(3, 0), GridMap::kFree);
  ASSERT_EQ(w.start_poses.size(), 1u);
  EXPECT_DOUBLE_EQ(w.start_poses[0].yaw, 1.57);
  EXPECT_DOUBLE_EQ(w.completion_ratio, 0.9);
  EXPECT_EQ(w.step_limit, 30);
}

TEST_F(WorldTest, RefusesMalformedWorldsNamingFileAndProblem) {
  WritePgm("m.pgm", {0, 0, 254, 254}, 2, 2);
  WritePgm("walls.pgm", {0, 0, 0, 0}, 2, 2);
  const std::string missing_image = WriteYaml("a.yaml", "image: nope.png\nresolution: 0.1\norigin: [0, 0, 0]\n");
  EXPECT_NE(ErrorOf(missing_image).find("a.yaml"), std::string::npos);
  EXPECT_NE(ErrorOf(missing_image).find("does not exist"), std::string::npos);

  const std::string bad_yaml = WriteYaml("b.yaml", "image: [m.pgm\nresolution: 0.1\n");
  EXPECT_NE(ErrorOf(bad_yaml).find("b.yaml: bad YAML"), std::string::npos);

  const std::string no_res = WriteYaml("c.yaml", "image: m.pgm\norigin: [0, 0, 0]\n");
  EXPECT_NE(ErrorOf(no_res).find("missing key 'resolution'"), std::string::npos);

  const std::string no_free = WriteYaml("d.yaml", "image: walls.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  EXPECT_NE(ErrorOf(no_free).find("no free space"), std::string::npos);

  const std::string in_wall = WriteYaml("e.yaml",
      "image: m.pgm\nresolution: 1.0\norigin: [0, 0, 0]\nexplore:\n  start_poses: [[0.5, 1.5, 0]]\n");
  EXPECT_NE(ErrorOf(in_wall).find("inside a wall"), std::string::npos);

  EXPECT_NE(ErrorOf((dir_ / "none.yaml").string()).find("does not exist"), std::string::npos);

  std::ofstream(dir_ / "broken.png") << "not a png";
  const std::string bad_png = WriteYaml("f.yaml", "image: broken.png\nresolution: 0.1\norigin: [0, 0, 0]\n");
  EXPECT_NE(ErrorOf(bad_png).find("cannot decode PNG"), std::string::npos);
}

TEST(World, LoadsTheShippedWorlds) {
  for (const char* name : {"simple", "complex"}) {
    const World w = LoadWorld(std::string(EXPLORE_SOURCE_DIR) + "/worlds/" + name + ".yaml");
    EXPECT_GT(w.map.CountFree(), 1000) << name;
    EXPECT_FALSE(w.start_poses.empty()) << name;
  }
}

}  // namespace
}  // namespace explore::grid
