#include "explore/nav/astar_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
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
  int s = costmap.Index(start.x(), start.y());
  if (!costmap.Traversable(start.x(), start.y())) {
    const auto near = TraversableNear(costmap, start.x(), start.y(), options_.start_escape_radius_m);
    if (near.empty()) {
      result.status = PlanStatus::kStartBlocked;
      return result;
    }
    s = near.front();
    result.start_moved = true;
  }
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
  if (Search(costmap, s, goals.front(), options_.jump_points, &result)) {
    Extract(costmap, goals.front(), &result);
    return result;
  }
  if (result.status == PlanStatus::kTimedOut) return result;
  if (goals.size() > 1) {
    // A plain search that fails has expanded the whole component of the start with optimal
    // costs, so the nearest reachable goal candidate can be read off directly. A jump point
    // search reaches only its jump points, so it searches again without them.
    if (options_.jump_points) {
      Search(costmap, s, goals.front(), false, &result);
      if (result.status == PlanStatus::kTimedOut) return result;
    }
    for (size_t k = 1; k < goals.size(); ++k) {
      if (Reached(goals[k])) {
        Extract(costmap, goals[k], &result);
        result.goal_moved = goals[k] != requested;
        return result;
      }
    }
  }
  // A goal that only lacked clearance was a free cell with no way there.
  result.goal_moved = false;
  result.status = goal_blocked ? PlanStatus::kGoalBlocked : PlanStatus::kNoPath;
  return result;
}

namespace {
// Buckets of the open list, in cell lengths of f. Narrower buckets hold fewer cells out of order
// (fewer re-expansions), wider ones cost fewer empty-bucket steps; 0.5 was the fastest on the
// benchmark grids (+0.4% expansions over an exactly ordered heap).
constexpr double kBucketWidth = 0.5;

// Direction indices (kMoveDx/kMoveDy): the diagonal made of straight x move kx (0 or 1) and
// straight y move ky (2 or 3), and the straight parts of diagonal k (4..7).
constexpr int Diagonal(int kx, int ky) { return 4 + kx + 2 * (ky - 2); }
constexpr int StraightX(int k) { return (k - 4) & 1; }
constexpr int StraightY(int k) { return 2 + ((k - 4) >> 1); }
// The two straight moves across straight move k.
constexpr unsigned kAcross[4] = {0x0c, 0x0c, 0x03, 0x03};
}  // namespace

bool AStarPlanner::Search(const Costmap& costmap, int start, int goal, bool jump_points,
                          PlanResult* result) {
  const int stride = costmap.padded_stride();
  const size_t n = static_cast<size_t>(stride) * (costmap.height() + 2);
  if (g_.size() != n) {
    g_.assign(n, kUnreached);
    parent_.assign(n, -1);
    reached_.clear();
  }
  for (const int32_t i : reached_) g_[i] = kUnreached;
  reached_.clear();
  const uint8_t* cost = costmap.padded_costs();
  const uint8_t* moves = costmap.padded_moves();
  const uint8_t* flat = costmap.padded_flat();
  double* gs = g_.data();
  int32_t* parent = parent_.data();
  const int gx = goal % stride, gy = goal / stride;
  int offs[8];
  double step[8];
  for (int k = 0; k < 8; ++k) {
    offs[k] = kMoveDy[k] * stride + kMoveDx[k];
    step[k] = k < 4 ? 1.0 : kSqrt2d;
  }
  auto h = [&](int x, int y) { return static_cast<double>(Octile(x - gx, y - gy)); };

  // Jump point search (no corner cutting). Through a flat cell every move costs its length, and
  // of the equal-cost orders of a path's moves one suffices: a cell reached along straight
  // move k needs only k itself, plus, for each side s whose cell is open beside it but closed
  // beside the cell before (a corner only it can round), s and the diagonal of k and s; a cell
  // reached diagonally needs its diagonal and the diagonal's two straight parts (with no corner
  // cutting both cells beside a diagonal step are open, so nothing else is forced). A jump
  // follows one such line from cell to cell and stops at the first cell that needs more: the
  // goal, a cell that is not flat (it expands all its moves, at their costs), a cell with a
  // side to round, or, on a diagonal, a cell whose straight parts lead to such a cell. Every
  // cell a jump passes costs 0, so the jump costs its length.
  // A straight jump from cell j along k: the cell it stops at, or -1 at a wall; *steps cells on.
  auto jump_straight = [&](int j, int k, int* steps) {
    const int off = offs[k];
    const unsigned across = kAcross[k];
    for (int n = 1; (moves[j] >> k) & 1u; ++n) {
      j += off;
      if (j == goal || !flat[j] || (moves[j] & ~moves[j - off] & across)) {
        *steps = n;
        return j;
      }
    }
    return -1;
  };
  // The moves a flat cell reached along direction d (8 = the start) needs, as a bit set.
  auto pruned = [&](int i, int d) -> unsigned {
    if (d == 8) return 0xffu;
    if (d >= 4) return 1u << d | 1u << StraightX(d) | 1u << StraightY(d);
    unsigned out = 1u << d;
    const unsigned corners = moves[i] & ~moves[i - offs[d]] & kAcross[d];
    for (unsigned c = corners; c != 0; c &= c - 1) {
      const int s = __builtin_ctz(c);
      out |= 1u << s | 1u << (d < 2 ? Diagonal(d, s) : Diagonal(s, d));
    }
    return out;
  };

  // The open list is a bucket queue, not a heap: cells within one bucket (f within
  // kBucketWidth) expand in any order, so a cell can close with a cost that a cell of the same
  // bucket later improves. Such a cell reopens and expands again (label correcting), and the
  // search ends only when the goal's bucket is empty: f never decreases along an edge
  // (consistent heuristic), so every cell that could still improve the goal lies in a bucket
  // no later than the goal's. Costs are therefore exact, as with a heap.
  // Along an edge f grows by at most twice its cost (the heuristic changes by at most the
  // edge's length): one step at the highest cost, or a jump across the whole map.
  const double longest_jump = jump_points ? kSqrt2d * std::max(costmap.width(), costmap.height())
                                          : 0.0;
  const double max_f_step =
      std::max(kSqrt2d * step_mult_[Costmap::kMaxNonLethal] + kSqrt2d, 2.0 * longest_jump) + 1.0;
  const int sx = start % stride, sy = start / stride;
  queue_.Reset(h(sx, sy), kBucketWidth, max_f_step);
  gs[start] = 0.0;
  parent[start] = -1;
  reached_.push_back(start);
  queue_.push(h(sx, sy), {0.0, start, 8});
  const auto t0 = std::chrono::steady_clock::now();
  int64_t expansions = 0, goal_bucket = -1;
  auto reach = [&](int from, int j, int k, double g, int x, int y) {
    // A cell expanded already is compared too: one expanded out of order reopens here.
    if (g >= gs[j]) return;
    if (gs[j] == kUnreached) reached_.push_back(j);
    gs[j] = g;
    parent[j] = from;
    queue_.push(g + h(x, y), {g, j, static_cast<uint8_t>(k)});
  };
  while (!queue_.empty()) {
    int64_t bucket;
    const Open entry = queue_.pop(&bucket);
    // The search is bound by memory latency on a large map: start loading the next cell's cost
    // and moves while this one expands.
    if (const Open* next = queue_.next_in_bucket()) {
      __builtin_prefetch(&gs[next->cell]);
      __builtin_prefetch(&moves[next->cell]);
    }
    if (goal_bucket >= 0 && bucket > goal_bucket) break;
    // Each push lowers the cell's cost, so only its latest entry carries the cost it has.
    if (entry.g > gs[entry.cell]) continue;
    const int i = entry.cell;
    if (i == goal) {
      goal_bucket = bucket;
      continue;
    }
    ++expansions;
    const bool over_count = options_.max_expansions > 0 && expansions >= options_.max_expansions;
    if (over_count || ((expansions & 255) == 0 && options_.time_budget_s > 0.0)) {
      const bool over_time =
          over_count ||
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
              options_.time_budget_s;
      if (over_time) {
        result->status = PlanStatus::kTimedOut;
        result->expansions += expansions;
        return false;
      }
    }
    const int y = i / stride, x = i - y * stride;
    const double gi = entry.g;
    if (!jump_points || !flat[i]) {
      for (unsigned legal = moves[i]; legal != 0; legal &= legal - 1) {
        const int k = __builtin_ctz(legal);
        const int j = i + offs[k];
        reach(i, j, k, gi + step[k] * step_mult_[cost[j]], x + kMoveDx[k], y + kMoveDy[k]);
      }
      continue;
    }
    for (unsigned wanted = pruned(i, entry.dir) & moves[i]; wanted != 0; wanted &= wanted - 1) {
      const int k = __builtin_ctz(wanted);
      int n;
      if (k < 4) {
        const int j = jump_straight(i, k, &n);
        if (j >= 0) reach(i, j, k, gi + n, x + n * kMoveDx[k], y + n * kMoveDy[k]);
        continue;
      }
      // A diagonal jump. A cell on it whose straight parts stop somewhere is expanded here,
      // without a trip through the open list (it would be expanded the same way, with the cost
      // it has now, and a lower cost found later reaches it again), and the diagonal goes on
      // from it (Harabor and Grastien 2014, intermediate node pruning).
      const int off = offs[k], kx = StraightX(k), ky = StraightY(k);
      int from = i, fx = x, fy = y, j = i;
      double gf = gi;
      for (n = 1; (moves[j] >> k) & 1u; ++n) {
        j += off;
        const double g = gf + n * kSqrt2d;
        const int jx = fx + n * kMoveDx[k], jy = fy + n * kMoveDy[k];
        if (j == goal || !flat[j]) {
          reach(from, j, k, g, jx, jy);
          break;
        }
        int na, nb;
        const int a = jump_straight(j, kx, &na), b = jump_straight(j, ky, &nb);
        if (a < 0 && b < 0) continue;
        if (a >= 0) __builtin_prefetch(&gs[a]);
        if (b >= 0) __builtin_prefetch(&gs[b]);
        // Reached as cheaply before: as a jump point would, the diagonal ends here.
        if (g >= gs[j]) break;
        if (gs[j] == kUnreached) reached_.push_back(j);
        gs[j] = g;
        parent[j] = from;
        ++expansions;
        if (a >= 0) reach(j, a, kx, g + na, jx + na * kMoveDx[kx], jy);
        if (b >= 0) reach(j, b, ky, g + nb, jx, jy + nb * kMoveDy[ky]);
        from = j;
        fx = jx;
        fy = jy;
        gf = g;
        n = 0;
      }
    }
  }
  result->expansions += expansions;
  if (goal_bucket >= 0) return true;
  result->status = PlanStatus::kNoPath;
  return false;
}

void AStarPlanner::Extract(const Costmap& costmap, int goal, PlanResult* result) const {
  const int stride = costmap.padded_stride();
  result->cells.clear();
  // Walk back line by line (each cell's parent lies on a straight or diagonal line from it),
  // cell by cell along each, tracking the cell so no index is divided per step.
  int x = goal % stride, y = goal / stride, diagonals = 0;
  result->cells.emplace_back(x - 1, y - 1);
  for (int i = goal; parent_[i] >= 0;) {
    const int from = parent_[i];
    const int dx = (from % stride < x) - (from % stride > x);
    const int dy = (from / stride < y) - (from / stride > y);
    for (; i != from; i -= dy * stride + dx) {
      diagonals += dx != 0 && dy != 0;
      x -= dx;
      y -= dy;
      result->cells.emplace_back(x - 1, y - 1);
    }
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
