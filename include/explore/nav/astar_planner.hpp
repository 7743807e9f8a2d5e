#pragma once
// Grid A*: 8-connected, exact sqrt(2) diagonals, octile heuristic, cost-aware, no corner cutting.

#include <cstdint>
#include <string>
#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/nav/costmap.hpp"
#include "explore/nav/bucket_queue.hpp"

namespace explore::nav {

/// Outcome of a planning request; callers act on it (navigation2 style).
enum class PlanStatus {
  kSuccess,        ///< a path from start to goal
  kStartOutOfMap,  ///< the start lies outside the costmap
  kGoalOutOfMap,   ///< the goal lies outside the costmap
  kStartBlocked,   ///< start in collision and no free cell within start_escape_radius_m
  kGoalBlocked,    ///< goal in collision or unknown, and no reachable cell within goal_tolerance_m
  kNoPath,         ///< start and goal are free but not connected
  kTimedOut,       ///< gave up after max_expansions or the time budget
};

/// Human-readable name of a status ("no_path", ...), used in action results and logs.
const char* ToString(PlanStatus status);

struct AStarOptions {
  double cost_factor = 3.0;           ///< step cost = length * (1 + cost_factor * cost / 252), >= 0
  double start_escape_radius_m = 0.5; ///< search this far for a free cell when the start is blocked
  double goal_tolerance_m = 0.5;      ///< move a blocked goal to a reachable cell this close
  /// A goal cell nearer than this to an obstacle (cell centre to obstacle cell, metres) moves
  /// to the nearest reachable cell that is this clear, within goal_clearance_radius_m; if none
  /// is, it stays (a blocked one moves as above). 0 = only goals in collision move. The local
  /// planner keeps the footprint its obstacle distance from walls, so goals right at a wall are
  /// places the robot cannot stand.
  double goal_clearance_m = 0.0;
  /// How far a free goal may move for clearance, metres: keep it within the controller's goal
  /// tolerance, or the robot succeeds somewhere the caller did not ask for.
  double goal_clearance_radius_m = 0.2;
  int64_t max_expansions = 0;         ///< 0 = no limit
  double time_budget_s = 1.0;         ///< wall-clock budget, 0 = no limit
};

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<Eigen::Vector2i> cells;  ///< start to goal, map cells
  std::vector<Eigen::Vector2d> path_m; ///< cell centres, world frame, metres
  double cost = 0.0;                   ///< path cost in cell lengths, cost-weighted
  double length_m = 0.0;               ///< geometric length of the cell path
  bool start_moved = false;            ///< start escaped to the nearest free cell
  bool goal_moved = false;             ///< goal moved to the nearest reachable cell
  int64_t expansions = 0;
  bool ok() const { return status == PlanStatus::kSuccess; }
};

/// A* over a Costmap's padded cost array. Keeps its search buffers between calls, so repeated
/// plans on the same map allocate nothing. Not thread-safe; use one planner per thread.
class AStarPlanner {
 public:
  explicit AStarPlanner(AStarOptions options = {});

  /// Plans between world points (metres).
  PlanResult Plan(const Costmap& costmap, const Eigen::Vector2d& start_m,
                  const Eigen::Vector2d& goal_m);
  /// Plans between map cells.
  PlanResult PlanCells(const Costmap& costmap, Eigen::Vector2i start, Eigen::Vector2i goal);

  /// Dijkstra from a map cell over the same moves and step costs as a plan: the cost of the
  /// cheapest path to every map cell, row-major [height * width], in cell lengths (times the
  /// resolution: metres when cost_factor is 0); +inf where no path leads or the time budget ran
  /// out first. A blocked start escapes as in PlanCells; with no free cell near, all +inf.
  std::vector<float> CostsFrom(const Costmap& costmap, Eigen::Vector2i start);

  const AStarOptions& options() const { return options_; }

 private:
  /// A* from start to goal (padded indices); true when the goal was reached, with its optimal
  /// cost. On failure the whole component of the start is closed, each cell with its optimal
  /// cost. kHeuristic false: Dijkstra (goal -1 closes the whole component).
  template <bool kHeuristic>
  bool Search(const Costmap& costmap, int start, int goal, PlanResult* result);
  /// Traversable cells within radius_m of a cell (padded indices), nearest first; with
  /// clearance_m > 0 the cells at least that far from obstacles and in sight of the cell come
  /// first (nearest first), then the others unless clear_only.
  std::vector<int> TraversableNear(const Costmap& costmap, int cx, int cy, double radius_m,
                                   double clearance_m = 0.0, bool clear_only = false) const;
  /// The padded index a search starts from: the cell itself, or (blocked) the nearest
  /// traversable cell within start_escape_radius_m; -1 when there is none.
  int StartCell(const Costmap& costmap, Eigen::Vector2i start) const;
  void Extract(const Costmap& costmap, int goal, PlanResult* result) const;
  bool Closed(int i) const { return state_[i] == closed_stamp_; }

  AStarOptions options_;
  // Per cell, in separate arrays so the common check (closed already?) touches 2 bytes:
  // state_ == closed_stamp_: closed, == closed_stamp_ - 1: open, else not seen this search.
  // Stamps advance by 2 per search, so nothing is cleared between searches.
  std::vector<uint16_t> state_;
  std::vector<double> g_;        // cost from the start, valid when open or closed
  std::vector<uint8_t> parent_;  // direction index (0..7) of the step into the cell, 8 = start
  uint16_t closed_stamp_ = 1;
  // Padded cell indices by f, in buckets (see Search for why that stays exact). A superseded
  // entry pops after its cell is closed and is skipped.
  BucketQueue<int32_t> queue_;
  double step_mult_[256];
};

}  // namespace explore::nav
