#include "explore/nav/astar_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

namespace explore::nav {
namespace {

constexpr float kSqrt2 = 1.41421356237309504880f;
constexpr double kSqrt2d = 1.41421356237309504880;

// Octile distance: the exact 8-connected length between cells on an empty grid.
inline float Octile(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  return dx > dy ? dx + (kSqrt2 - 1.0f) * dy : dy + (kSqrt2 - 1.0f) * dx;
}

// Per direction k of the step p -> i into a cell, the moves out of i that cannot improve their
// target j: j == p, or j a straight neighbour of p. The expansion of p that set g(i) also
// relaxed j, at g(p) + m(j) (a straight step into j, multiplier m >= 1); through i it would
// cost g(p) + s m(i) + s' m(j) > g(p) + m(j) (step lengths s, s' >= 1). A straight step is
// legal wherever its target is traversable, so p's step existed whenever i's does. On a grid
// with 20% random obstacles 5.3 legal moves per expansion become 3.0. Index 8 (the start, no
// parent) prunes nothing.
struct RelaxedByParent {
  unsigned masks[9] = {};
  constexpr RelaxedByParent() {
    for (int k = 0; k < 8; ++k) {
      for (int m = 0; m < 8; ++m) {
        const int jx = kMoveDx[k] + kMoveDx[m], jy = kMoveDy[k] + kMoveDy[m];  // j from p
        const int manhattan = (jx < 0 ? -jx : jx) + (jy < 0 ? -jy : jy);
        if (manhattan <= 1) masks[k] |= 1u << m;
      }
    }
  }
};
constexpr RelaxedByParent kRelaxedByParent;

// True when every cell after the first on the straight segment between the two cells is
// traversable.
bool InSight(const Costmap& costmap, int x0, int y0, int x1, int y1) {
  const int n = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
  for (int k = 1; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
    const int y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
    if (!costmap.Traversable(x, y)) return false;
  }
  return true;
}

}  // namespace

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSuccess: return "success";
    case PlanStatus::kStartOutOfMap: return "start_out_of_map";
    case PlanStatus::kGoalOutOfMap: return "goal_out_of_map";
    case PlanStatus::kStartBlocked: return "start_blocked";
    case PlanStatus::kGoalBlocked: return "goal_blocked";
    case PlanStatus::kNoPath: return "no_path";
    case PlanStatus::kTimedOut: return "timed_out";
  }
  return "unknown";
}

AStarPlanner::AStarPlanner(AStarOptions options) : options_(options) {
  // Multipliers below 1 would break the heuristic's admissibility and the move pruning.
  if (!(options_.cost_factor >= 0.0)) throw std::invalid_argument("cost_factor must be >= 0");
  for (int c = 0; c < 256; ++c) {
    step_mult_[c] = static_cast<double>(
        1.0 + options_.cost_factor * std::min(c, static_cast<int>(Costmap::kMaxNonLethal)) /
                  Costmap::kMaxNonLethal);
  }
}

PlanResult AStarPlanner::Plan(const Costmap& costmap, const Eigen::Vector2d& start_m,
                              const Eigen::Vector2d& goal_m) {
  Eigen::Vector2i s, g;
  costmap.WorldToCell(start_m.x(), start_m.y(), &s.x(), &s.y());
  costmap.WorldToCell(goal_m.x(), goal_m.y(), &g.x(), &g.y());
  return PlanCells(costmap, s, g);
}

std::vector<int> AStarPlanner::TraversableNear(const Costmap& costmap, int cx, int cy,
                                               double radius_m, double clearance_m,
                                               bool clear_only) const {
  const int r = static_cast<int>(std::floor(radius_m / costmap.resolution_m()));
  std::vector<std::tuple<bool, int, int>> cells;  // (not clear, squared distance, padded index)
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const int d2 = dx * dx + dy * dy;
      if (d2 > r * r || !costmap.Traversable(cx + dx, cy + dy)) continue;
      // A clear cell counts only in sight of the requested one: a goal at a wall should move
      // off the wall, not to the room behind it.
      const bool clear = costmap.distance_m(cx + dx, cy + dy) >= clearance_m &&
                         (clearance_m <= 0.0 || InSight(costmap, cx, cy, cx + dx, cy + dy));
      if (clear_only && !clear) continue;
      cells.emplace_back(!clear, d2, costmap.Index(cx + dx, cy + dy));
    }
  }
  std::sort(cells.begin(), cells.end());
  std::vector<int> out;
  out.reserve(cells.size());
  for (const auto& c : cells) out.push_back(std::get<2>(c));
  return out;
}

int AStarPlanner::StartCell(const Costmap& costmap, Eigen::Vector2i start) const {
  if (costmap.Traversable(start.x(), start.y())) return costmap.Index(start.x(), start.y());
  const auto near = TraversableNear(costmap, start.x(), start.y(), options_.start_escape_radius_m);
  return near.empty() ? -1 : near.front();
}

PlanResult AStarPlanner::PlanCells(const Costmap& costmap, Eigen::Vector2i start,
                                   Eigen::Vector2i goal) {
  PlanResult result;
  if (!costmap.InBounds(start.x(), start.y())) {
    result.status = PlanStatus::kStartOutOfMap;
    return result;
  }
  if (!costmap.InBounds(goal.x(), goal.y())) {
    result.status = PlanStatus::kGoalOutOfMap;
    return result;
  }
  const int s = StartCell(costmap, start);
  if (s < 0) {
    result.status = PlanStatus::kStartBlocked;
    return result;
  }
  result.start_moved = s != costmap.Index(start.x(), start.y());
  const int requested = costmap.Index(goal.x(), goal.y());
  const bool goal_blocked = !costmap.Traversable(goal.x(), goal.y());
  std::vector<int> goals{requested};
  if (goal_blocked || costmap.distance_m(goal.x(), goal.y()) < options_.goal_clearance_m) {
    const double radius_m =
        goal_blocked ? options_.goal_tolerance_m
                     : std::min(options_.goal_tolerance_m, options_.goal_clearance_radius_m);
    goals = TraversableNear(costmap, goal.x(), goal.y(), radius_m, options_.goal_clearance_m,
                            /*clear_only=*/!goal_blocked);
    // A free goal that only lacks clearance falls back to itself, never to a cell elsewhere.
    if (!goal_blocked) goals.push_back(requested);
    if (goals.empty()) {
      result.status = PlanStatus::kGoalBlocked;
      return result;
    }
    result.goal_moved = goals.front() != requested;
  }
  if (Search<true>(costmap, s, goals.front(), &result)) {
    Extract(costmap, goals.front(), &result);
    return result;
  }
  if (result.status == PlanStatus::kTimedOut) return result;
  // The failed search closed the whole component of the start with optimal costs, so the
  // nearest reachable goal candidate can be read off directly.
  for (size_t k = 1; k < goals.size(); ++k) {
    if (Closed(goals[k])) {
      Extract(costmap, goals[k], &result);
      result.goal_moved = goals[k] != requested;
      return result;
    }
  }
  // A goal that only lacked clearance was a free cell with no way there.
  result.goal_moved = false;
  result.status = goal_blocked ? PlanStatus::kGoalBlocked : PlanStatus::kNoPath;
  return result;
}

std::vector<float> AStarPlanner::CostsFrom(const Costmap& costmap, Eigen::Vector2i start) {
  const int w = costmap.width(), h = costmap.height();
  std::vector<float> out(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
  if (!costmap.InBounds(start.x(), start.y())) return out;
  const int s = StartCell(costmap, start);
  if (s < 0) return out;
  PlanResult result;
  Search<false>(costmap, s, /*goal=*/-1, &result);
  // Timed out: the cells not yet closed stay at infinity.
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = costmap.Index(x, y);
      if (Closed(i)) out[static_cast<size_t>(y) * w + x] = static_cast<float>(g_[i]);
    }
  }
  return out;
}

namespace {
// Buckets of the open list, in cell lengths of f. Narrower buckets hold fewer cells out of order
// (fewer re-expansions), wider ones cost fewer empty-bucket steps; 0.5 was the fastest on the
// benchmark grids (+0.4% expansions over an exactly ordered heap).
constexpr double kBucketWidth = 0.5;
}  // namespace

template <bool kHeuristic>
bool AStarPlanner::Search(const Costmap& costmap, int start, int goal, PlanResult* result) {
  const int stride = costmap.padded_stride();
  const size_t n = static_cast<size_t>(stride) * (costmap.height() + 2);
  if (state_.size() != n) {
    state_.assign(n, 0);
    g_.assign(n, 0.0);
    parent_.assign(n, 8);
    closed_stamp_ = 1;
  }
  closed_stamp_ += 2;
  if (closed_stamp_ < 3) {  // wrapped around: clear the stamps once
    std::fill(state_.begin(), state_.end(), 0);
    closed_stamp_ = 3;
  }
  const uint16_t closed = closed_stamp_, open = closed_stamp_ - 1;
  const uint8_t* cost = costmap.padded_costs();
  const uint8_t* moves = costmap.padded_moves();
  uint16_t* state = state_.data();
  double* gs = g_.data();
  uint8_t* parent = parent_.data();
  const int gx = goal % stride, gy = goal / stride;
  int offs[8];
  double step[8];
  for (int k = 0; k < 8; ++k) {
    offs[k] = kMoveDy[k] * stride + kMoveDx[k];
    step[k] = k < 4 ? 1.0 : kSqrt2d;
  }
  // Without a heuristic this is Dijkstra: it closes every cell it can reach.
  auto h = [&](int x, int y) {
    return kHeuristic ? static_cast<double>(Octile(x - gx, y - gy)) : 0.0;
  };

  // The open list is a bucket queue, not a heap: cells within one bucket (f within
  // kBucketWidth) expand in any order, so a cell can close with a cost that a cell of the same
  // bucket later improves. Such a cell reopens and expands again (label correcting), and the
  // search ends only when the goal's bucket is empty: f never decreases along an edge
  // (consistent heuristic), so every cell that could still improve the goal lies in a bucket
  // no later than the goal's. Costs are therefore exact, as with a heap.
  // Along an edge f grows by at most the step cost plus the heuristic's change.
  const double max_f_step = kSqrt2d * step_mult_[Costmap::kMaxNonLethal] + kSqrt2d;
  const int sx = start % stride, sy = start / stride;
  queue_.Reset(h(sx, sy), kBucketWidth, max_f_step);
  gs[start] = 0.0;
  parent[start] = 8;
  state[start] = open;
  queue_.push(h(sx, sy), start);
  const auto t0 = std::chrono::steady_clock::now();
  int64_t expansions = 0, goal_bucket = -1;
  while (!queue_.empty()) {
    int64_t bucket;
    const int i = queue_.pop(&bucket);
    if (goal_bucket >= 0 && bucket > goal_bucket) break;
    if (state[i] == closed) continue;  // a superseded entry
    state[i] = closed;
    if (i == goal) {
      goal_bucket = bucket;
      continue;
    }
    ++expansions;
    const bool over_count = options_.max_expansions > 0 && expansions >= options_.max_expansions;
    if (over_count || ((expansions & 4095) == 0 && options_.time_budget_s > 0.0)) {
      const bool over_time =
          over_count ||
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
              options_.time_budget_s;
      if (over_time) {
        result->status = PlanStatus::kTimedOut;
        result->expansions = expansions;
        return false;
      }
    }
    const int y = i / stride, x = i - y * stride;
    const double gi = gs[i];
    for (unsigned legal = moves[i] & ~kRelaxedByParent.masks[parent[i]]; legal != 0;
         legal &= legal - 1) {
      const int k = __builtin_ctz(legal);
      const int j = i + offs[k];
      const double g = gi + step[k] * step_mult_[cost[j]];
      // Closed cells are compared too: one closed out of order reopens here.
      if (state[j] >= open && g >= gs[j]) continue;
      gs[j] = g;
      parent[j] = static_cast<uint8_t>(k);
      state[j] = open;
      queue_.push(g + h(x + kMoveDx[k], y + kMoveDy[k]), j);
    }
  }
  result->expansions = expansions;
  if (goal_bucket >= 0) return true;
  result->status = PlanStatus::kNoPath;
  return false;
}

void AStarPlanner::Extract(const Costmap& costmap, int goal, PlanResult* result) const {
  const int stride = costmap.padded_stride();
  result->cells.clear();
  // Walk back by direction, tracking the cell so no index is divided per step.
  int x = goal % stride, y = goal / stride, diagonals = 0;
  for (int i = goal;;) {
    result->cells.emplace_back(x - 1, y - 1);
    const uint8_t k = parent_[i];
    if (k == 8) break;
    diagonals += k >= 4;
    x -= kMoveDx[k];
    y -= kMoveDy[k];
    i -= kMoveDy[k] * stride + kMoveDx[k];
  }
  std::reverse(result->cells.begin(), result->cells.end());
  const size_t n = result->cells.size();
  result->path_m.resize(n);
  for (size_t k = 0; k < n; ++k) {
    Eigen::Vector2d& p = result->path_m[k];
    costmap.CellCenter(result->cells[k].x(), result->cells[k].y(), &p.x(), &p.y());
  }
  const int straights = static_cast<int>(n) - 1 - diagonals;
  result->length_m = (straights + kSqrt2d * diagonals) * costmap.resolution_m();
  result->cost = g_[goal];
  result->status = PlanStatus::kSuccess;
}

}  // namespace explore::nav
