#pragma once
// A simulation world: a map_server map plus the optional `explore:` block (worlds/README.md).

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/grid/grid_map.hpp"

namespace explore::grid {

/// Raised for any malformed world; what() names the file and the problem.
class WorldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Everything a world file defines.
struct World {
  std::string yaml_path;            ///< absolute path of the YAML file it was loaded from
  std::string image_path;           ///< absolute path of the map image
  GridMap map;                      ///< ground-truth occupancy (0 free, 100 occupied, -1 unknown)
  std::vector<Pose2> start_poses;   ///< explicit start poses, world frame; may be empty
  std::optional<Box2> start_region; ///< region for random starts, world frame, metres
  double completion_ratio = 0.95;   ///< exploration rate that ends an episode as done
  int step_limit = 0;               ///< decisions per episode, 0 = the trainer's default
};

/// Loads and validates a world YAML. Throws WorldError naming the file for a missing or
/// undecodable image, bad YAML, missing keys, no free space, or a start pose in a wall.
World LoadWorld(const std::string& yaml_path);

/// Builds a World from an in-memory map (tests, bindings); validates the same way as LoadWorld.
World MakeWorld(GridMap map, std::vector<Pose2> start_poses = {},
                const std::string& name = "<memory>");

}  // namespace explore::grid
