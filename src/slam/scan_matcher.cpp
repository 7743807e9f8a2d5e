#include "explore/slam/scan_matcher.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <tuple>
#include <utility>

#include <Eigen/Eigenvalues>
#include <ceres/tiny_solver.h>

#include "explore/slam/field_cost.hpp"
#include "explore/slam/likelihood_grid.hpp"
#include "explore/slam/scan.hpp"

namespace explore::slam {
namespace {

// std::floor for values in int range without SSE4.1's roundsd: the baseline x86-64 build
// otherwise emulates it in a dozen instructions, per point and candidate angle.
inline int FloorToInt(double v) {
  const int i = static_cast<int>(v);  // truncates toward zero
  return i - (v < i);
}

inline int FloorDiv(int v, int d) {
  const int q = v / d;
  return q - (v - q * d < 0);
}

// Adds cells[(cy + lo + j) * w + cx + lo + i] to out[j * side + i] for every i, j in [0, side)
// whose cell lies in the w x h grid. A compile-time side (kSide > 0) lets the compiler unroll
// and vectorise the rows of the usual windows.
template <int kSide>
inline void AddWindow(const uint8_t* cells, int w, int h, int cx, int cy, int lo, int side_arg,
                      int* out) {
  const int side = kSide > 0 ? kSide : side_arg;
  const int x0 = cx + lo, y0 = cy + lo;
  if (x0 + side <= 0 || y0 + side <= 0 || x0 >= w || y0 >= h) return;
  const uint8_t* first = cells + static_cast<ptrdiff_t>(y0) * w + x0;
  if (x0 >= 0 && y0 >= 0 && x0 + side <= w && y0 + side <= h) {
    const uint8_t* row = first;
    for (int j = 0; j < side; ++j, row += w) {
      int* dst = out + j * side;
      for (int i = 0; i < side; ++i) dst[i] += row[i];
    }
    return;
  }
  // Near the grid's edge only the part of the window inside it counts.
  const int i0 = std::max(0, -x0), i1 = std::min(side, w - x0);
  const int j0 = std::max(0, -y0), j1 = std::min(side, h - y0);
  for (int j = j0; j < j1; ++j) {
    const uint8_t* row = first + static_cast<ptrdiff_t>(j) * w;
    int* dst = out + j * side;
    for (int i = i0; i < i1; ++i) dst[i] += row[i];
  }
}

// The fine cell of each scan point rotated by yaw and shifted by centre, handed to add(cx, cy).
template <typename Add>
void ForEachCell(const LikelihoodGrid& grid, const std::vector<Eigen::Vector2f>& points,
                 double yaw, const Eigen::Vector2d& centre, Add&& add) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double inv = 1.0 / grid.resolution_m();
  for (const Eigen::Vector2f& p : points) {
    const double x = c * p.x() - s * p.y() + centre.x();
    const double y = s * p.x() + c * p.y() + centre.y();
    add(FloorToInt((x - grid.origin_m().x()) * inv), FloorToInt((y - grid.origin_m().y()) * inv));
  }
}

template <int kSide>
void FineWindowOf(const LikelihoodGrid& grid, const std::vector<Eigen::Vector2f>& points,
                  double yaw, const Eigen::Vector2d& centre, int lo, int side, int* out) {
  const uint8_t* cells = grid.cells().data();
  const int w = grid.width(), h = grid.height();
  ForEachCell(grid, points, yaw, centre,
              [&](int cx, int cy) { AddWindow<kSide>(cells, w, h, cx, cy, lo, side, out); });
}

/// Sums of fine grid values of the points rotated by yaw and shifted by centre + (lo + i,
/// lo + j) cells, for every i, j in [0, side): the lookup table of one candidate angle, slid
/// over a window. scores has side^2 entries, index j * side + i.
void FineWindow(const LikelihoodGrid& grid, const std::vector<Eigen::Vector2f>& points,
                double yaw, const Eigen::Vector2d& centre, int lo, int side,
                std::vector<int>* scores) {
  scores->assign(static_cast<size_t>(side) * side, 0);
  int* out = scores->data();
  switch (side) {
    case 1: return FineWindowOf<1>(grid, points, yaw, centre, lo, side, out);
    case 3: return FineWindowOf<3>(grid, points, yaw, centre, lo, side, out);
    case 4: return FineWindowOf<4>(grid, points, yaw, centre, lo, side, out);
    case 9: return FineWindowOf<9>(grid, points, yaw, centre, lo, side, out);
    default: return FineWindowOf<0>(grid, points, yaw, centre, lo, side, out);
  }
}

template <int kSide>
void CoarseWindowOf(const CorrelationMap& map, const std::vector<Eigen::Vector2f>& points,
                    double yaw, const Eigen::Vector2d& centre, int half, int* out) {
  const CoarseGrid& coarse = map.coarse;
  const int f = coarse.factor(), w = coarse.sub_width(), h = coarse.sub_height();
  ForEachCell(map.fine, points, yaw, centre, [&](int cx, int cy) {
    const int bx = FloorDiv(cx, f), by = FloorDiv(cy, f);
    AddWindow<kSide>(coarse.phase(cx - bx * f, cy - by * f), w, h, bx, by, -half, 2 * half + 1,
                     out);
  });
}

/// Sums of coarse grid values of the points rotated by yaw and shifted by centre + (i f, j f)
/// fine cells, for every i, j in [-half, half] (f the coarse factor): upper bounds of the fine
/// sums over the f x f translations around each. scores has (2 half + 1)^2 entries, index
/// (j + half) * (2 half + 1) + (i + half).
void CoarseWindow(const CorrelationMap& map, const std::vector<Eigen::Vector2f>& points,
                  double yaw, const Eigen::Vector2d& centre, int half, std::vector<int>* scores) {
  const int side = 2 * half + 1;
  scores->assign(static_cast<size_t>(side) * side, 0);
  int* out = scores->data();
  switch (side) {
    case 5: return CoarseWindowOf<5>(map, points, yaw, centre, half, out);
    case 7: return CoarseWindowOf<7>(map, points, yaw, centre, half, out);
    case 9: return CoarseWindowOf<9>(map, points, yaw, centre, half, out);
    default: return CoarseWindowOf<0>(map, points, yaw, centre, half, out);
  }
}

// The bound grid of the branch and bound over coarse translations: M(x, y) is the maximum of
// the fine cells [x, x + W) x [y, y + W) (0 outside the grid) for x in [1 - W, w), y in
// [1 - W, h). A block of B x B coarse translations starting at (i0, j0) then bounds the coarse
// score of a point in fine cell (cx, cy) by M(cx + i0 f + lo, cy + j0 f + lo), W = B f, lo the
// coarse cells' offset -(f / 2): the union of the coarse cells' footprints.
class BlockBoundGrid {
 public:
  BlockBoundGrid(const LikelihoodGrid& fine, int window) : w_(window) {
    const int fw = fine.width(), fh = fine.height();
    width_ = fw + w_ - 1;
    height_ = fh + w_ - 1;
    // Each maximum over W is the maximum of two overlapping windows of the largest power of two
    // p <= W, built by doubling: first along the rows, then along the columns, a whole row at a
    // time. A padded line of n values keeps value u for the window starting at u - (W - 1).
    const int pad = w_ - 1;
    const int line = width_ + w_;  // one padded row, W zeros of tail
    std::vector<uint8_t> rows(static_cast<size_t>(height_ + w_) * width_, 0);
    std::vector<uint8_t> a(line), t(line);
    for (int y = 0; y < fh; ++y) {
      std::fill(a.begin(), a.end(), uint8_t{0});
      const uint8_t* src = fine.cells().data() + static_cast<size_t>(y) * fw;
      std::copy(src, src + fw, a.begin() + pad);
      SlidingMax(a.data(), t.data(), line, 1);
      std::copy(a.begin(), a.begin() + width_,
                rows.begin() + static_cast<size_t>(y + pad) * width_);
    }
    std::vector<uint8_t> scratch(rows.size());
    SlidingMax(rows.data(), scratch.data(), height_ + w_, width_);
    cells_.assign(rows.begin(), rows.begin() + static_cast<size_t>(height_) * width_);
  }

  /// M(x, y); 0 where the window lies outside the fine grid.
  int at(int x, int y) const {
    const int u = x + w_ - 1, v = y + w_ - 1;
    if (u < 0 || v < 0 || u >= width_ || v >= height_) return 0;
    return cells_[static_cast<size_t>(v) * width_ + u];
  }

 private:
  // For n lines of `stride` values each (stride 1: single values), line i becomes the
  // element-wise maximum of lines [i, i + W) (lines past n count as 0); tmp is scratch of the
  // same size.
  void SlidingMax(uint8_t* v, uint8_t* tmp, int n, int stride) const {
    const size_t total = static_cast<size_t>(n) * stride;
    std::copy(v, v + total, tmp);
    int p = 1;
    for (; 2 * p <= w_; p *= 2) {
      const size_t shift = static_cast<size_t>(p) * stride;
      for (size_t i = 0; i + shift < total; ++i) tmp[i] = std::max(tmp[i], tmp[i + shift]);
    }
    const size_t shift = static_cast<size_t>(w_ - p) * stride;
    const size_t split = total > shift ? total - shift : 0;
    for (size_t i = 0; i < split; ++i) v[i] = std::max(tmp[i], tmp[i + shift]);
    std::copy(tmp + split, tmp + total, v + split);
  }

  int w_;
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> cells_;
};

struct Candidate {
  double score;  // penalised response
  double response;
  double x, y, yaw;
  bool at_edge;  // on the outermost ring of coarse translations or angles
  int i, j, a;   // coarse translation (i, j) and heading a, in steps from the guess
};

// The branch and bound over coarse translations starts from blocks of kBoundBlock^2 of them at
// each heading and splits a block into four halves down to kLeafBlock, which are scored. Windows
// under two top blocks wide are searched exhaustively.
constexpr int kBoundBlock = 8;
constexpr int kLeafBlock = 4;

// The n best candidates of the coarse search over headings [-n_angles, n_angles] and
// translations [-half, half]^2, and every other candidate at least as good as the n-th (as the
// exhaustive search ranks them), by best-first branch and bound: a block of translations at a
// heading gets an upper bound of its scores from a BlockBoundGrid of its size; the block of the
// highest bound is split (or, at kLeafBlock, scored) until that bound is below the n-th best
// score found. make(a, i, j, sum) turns a coarse sum into a Candidate whose score is at most
// its response, sum * response_per_sum.
template <typename Make>
std::vector<Candidate> BestCoarseCandidates(const CorrelationMap& map,
                                            const std::vector<Eigen::Vector2f>& points,
                                            const Pose2& guess, int half, int n_angles, size_t n,
                                            double response_per_sum,
                                            const CorrelativeScanMatcherOptions& o, Make&& make) {
  const LikelihoodGrid& fine = map.fine;
  const CoarseGrid& coarse = map.coarse;
  const int f = coarse.factor(), sw = coarse.sub_width(), sh = coarse.sub_height();
  const int lo = -(f / 2);
  std::vector<BlockBoundGrid> grids;  // grids[k]: blocks of kBoundBlock >> k translations
  for (int size = kBoundBlock; size >= kLeafBlock; size /= 2) grids.emplace_back(fine, size * f);
  // Each scan point at each heading: its fine cell and its coarse cell and phase.
  struct PointCell {
    int cx, cy, bx, by;
    const uint8_t* phase;
  };
  const Eigen::Vector2d centre(guess.x, guess.y);
  std::vector<std::vector<PointCell>> cells(2 * n_angles + 1);
  for (int a = -n_angles; a <= n_angles; ++a) {
    std::vector<PointCell>& c = cells[a + n_angles];
    c.reserve(points.size());
    ForEachCell(fine, points, guess.yaw + a * o.coarse_angle_step_rad, centre, [&](int cx, int cy) {
      const int bx = FloorDiv(cx, f), by = FloorDiv(cy, f);
      c.push_back({cx, cy, bx, by, coarse.phase(cx - bx * f, cy - by * f)});
    });
  }
  struct Block {
    int64_t bound;
    int a, i0, j0, level;
    bool operator<(const Block& r) const { return bound < r.bound; }
  };
  auto bound_of = [&](int a, int i0, int j0, int level) {
    const BlockBoundGrid& grid = grids[level];
    int64_t sum = 0;
    for (const PointCell& p : cells[a + n_angles]) {
      sum += grid.at(p.cx + lo + i0 * f, p.cy + lo + j0 * f);
    }
    return Block{sum, a, i0, j0, level};
  };
  std::priority_queue<Block> open;
  for (int a = -n_angles; a <= n_angles; ++a) {
    for (int j0 = -half; j0 <= half; j0 += kBoundBlock) {
      for (int i0 = -half; i0 <= half; i0 += kBoundBlock) open.push(bound_of(a, i0, j0, 0));
    }
  }
  std::vector<Candidate> out;
  std::priority_queue<double, std::vector<double>, std::greater<double>> best;  // the n best
  auto beaten = [&](int64_t bound) {
    return best.size() == n && static_cast<double>(bound) * response_per_sum < best.top();
  };
  int window[kLeafBlock * kLeafBlock];
  while (!open.empty()) {
    const Block b = open.top();
    open.pop();
    if (beaten(b.bound)) break;
    const int size = kBoundBlock >> b.level;
    if (size > kLeafBlock) {
      const int h = size / 2;
      for (int dj = 0; dj < size; dj += h) {
        for (int di = 0; di < size; di += h) {
          if (b.i0 + di > half || b.j0 + dj > half) continue;
          const Block child = bound_of(b.a, b.i0 + di, b.j0 + dj, b.level + 1);
          if (!beaten(child.bound)) open.push(child);
        }
      }
      continue;
    }
    std::fill(std::begin(window), std::end(window), 0);
    for (const PointCell& p : cells[b.a + n_angles]) {
      AddWindow<kLeafBlock>(p.phase, sw, sh, p.bx + b.i0, p.by + b.j0, 0, kLeafBlock, window);
    }
    for (int jj = 0; jj < kLeafBlock && b.j0 + jj <= half; ++jj) {
      for (int ii = 0; ii < kLeafBlock && b.i0 + ii <= half; ++ii) {
        const Candidate c = make(b.a, b.i0 + ii, b.j0 + jj, window[jj * kLeafBlock + ii]);
        if (best.size() == n && c.score < best.top()) continue;
        out.push_back(c);
        best.push(c.score);
        if (best.size() > n) best.pop();
      }
    }
  }
  return out;
}

// The refinement's least-squares problem for ceres::TinySolver in local, scaled parameters
// u = ((x - x0) / res, (y - y0) / res, (yaw - yaw0) / fine_angle_step): steps of the lattice are
// about 1, so one parameter tolerance means the same fraction of a cell and of an angle step.
// Residuals: FieldCost's one per point, then the prior
//   r_x = t_w (x - x0),  r_y = t_w (y - y0),  r_yaw = r_w (yaw - yaw0),
// which keeps the fit near the lattice optimum.
class RefineProblem {
 public:
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = 3 };

  RefineProblem(const FieldCost* field, const Pose2& start, double res_m, double angle_step_rad,
                double translation_weight, double rotation_weight)
      : field_(field),
        start_(start),
        scale_{res_m, res_m, angle_step_rad},
        prior_{translation_weight, translation_weight, rotation_weight},
        n_points_(field->num_residuals()),
        rowmajor_(static_cast<size_t>(3) * n_points_) {}

  int NumResiduals() const { return n_points_ + 3; }

  Pose2 PoseAt(const double* u) const {
    return {start_.x + scale_[0] * u[0], start_.y + scale_[1] * u[1],
            start_.yaw + scale_[2] * u[2]};
  }

  // jacobian: column-major, NumResiduals() x 3 (Eigen's default, as TinySolver expects).
  bool operator()(const double* u, double* residuals, double* jacobian) const {
    const Pose2 p = PoseAt(u);
    const double pose[3] = {p.x, p.y, p.yaw};
    const double* params[] = {pose};
    double* jac_rows[] = {rowmajor_.data()};
    if (!field_->Evaluate(params, residuals, jacobian != nullptr ? jac_rows : nullptr)) {
      return false;
    }
    const int n = NumResiduals();
    for (int k = 0; k < 3; ++k) residuals[n_points_ + k] = prior_[k] * scale_[k] * u[k];
    if (jacobian == nullptr) return true;
    for (int k = 0; k < 3; ++k) {
      double* col = jacobian + static_cast<ptrdiff_t>(k) * n;
      for (int i = 0; i < n_points_; ++i) col[i] = rowmajor_[3 * i + k] * scale_[k];
      for (int m = 0; m < 3; ++m) col[n_points_ + m] = m == k ? prior_[k] * scale_[k] : 0.0;
    }
    return true;
  }

 private:
  const FieldCost* field_;
  Pose2 start_;
  double scale_[3];
  double prior_[3];
  int n_points_;
  mutable std::vector<double> rowmajor_;
};

Pose2 Refine(const LikelihoodGrid& grid, const std::vector<Eigen::Vector2f>& points,
             const Pose2& start, const CorrelativeScanMatcherOptions& o) {
  const FieldCost::Interpolator interpolator(grid.cells().data(), grid.width(), grid.height());
  const double weight = 1.0 / std::sqrt(static_cast<double>(points.size()));
  const FieldCost field(&interpolator, &points, grid.origin_m().x(), grid.origin_m().y(),
                        1.0 / grid.resolution_m(), weight);
  const RefineProblem problem(&field, start, grid.resolution_m(), o.fine_angle_step_rad,
                              o.refine_translation_weight, o.refine_rotation_weight);
  ceres::TinySolver<RefineProblem> solver;
  solver.options.max_num_iterations = o.refine_max_iterations;
  solver.options.parameter_tolerance = o.refine_step_tolerance;
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  solver.Solve(problem, &u);
  const Pose2 pose = problem.PoseAt(u.data());
  // A refinement that runs off the lattice optimum's cell is not trusted.
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw) ||
      std::hypot(pose.x - start.x, pose.y - start.y) > 2.0 * grid.resolution_m() ||
      std::abs(pose.yaw - start.yaw) > 2.0 * o.fine_angle_step_rad + 1e-9) {
    return start;
  }
  return {pose.x, pose.y, NormalizeAngle(pose.yaw)};
}

}  // namespace

double CorrelativeScanMatcher::Penalty(double dx_m, double dy_m, double dyaw_rad) const {
  const CorrelativeScanMatcherOptions& o = options_;
  const double d = std::max(o.min_distance_penalty,
                            1.0 - o.distance_penalty_gain * (dx_m * dx_m + dy_m * dy_m) /
                                      o.distance_variance_penalty_m2);
  const double a = std::max(o.min_angle_penalty, 1.0 - o.angle_penalty_gain * dyaw_rad *
                                                           dyaw_rad /
                                                           o.angle_variance_penalty_rad2);
  return d * a;
}

double CorrelativeScanMatcher::SmearReach() const {
  // Zero cells past the smear, at least factor / 2 deep: the coarse cells just outside the
  // grid (not stored) then hold zero, so coarse scores bound fine ones up to the edge.
  return 3.0 * options_.smear_sigma_m +
         options_.resolution_m * (1 + std::max(1, options_.coarse_factor));
}

CorrelationMap CorrelativeScanMatcher::BuildMap(const std::vector<Eigen::Vector2f>& map_points_m,
                                                const Eigen::Vector2d& min_m,
                                                const Eigen::Vector2d& max_m,
                                                double margin_m) const {
  CorrelationMap map;
  if (map_points_m.empty()) return map;
  const double smear_reach = SmearReach() + std::max(0.0, margin_m);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector2d hi = -lo;
  for (const Eigen::Vector2f& p : map_points_m) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  lo = min_m.cwiseMax(lo - Eigen::Vector2d::Constant(smear_reach));
  hi = max_m.cwiseMin(hi + Eigen::Vector2d::Constant(smear_reach));
  if ((hi - lo).minCoeff() <= 0.0) return map;
  map.fine = LikelihoodGrid::Build(map_points_m, lo, hi, options_.resolution_m,
                                   options_.smear_sigma_m);
  map.coarse = CoarseGrid::Build(map.fine, std::max(1, options_.coarse_factor));
  return map;
}

bool CorrelativeScanMatcher::ExtendMap(CorrelationMap* map,
                                       const std::vector<Eigen::Vector2f>& map_points_m) const {
  if (map->empty()) return false;
  const LikelihoodGrid& fine = map->fine;
  const double reach = SmearReach();
  const Eigen::Vector2d lo = fine.origin_m() + Eigen::Vector2d::Constant(reach);
  const Eigen::Vector2d hi = fine.origin_m() +
                             fine.resolution_m() * Eigen::Vector2d(fine.width(), fine.height()) -
                             Eigen::Vector2d::Constant(reach);
  for (const Eigen::Vector2f& p : map_points_m) {
    if (p.x() < lo.x() || p.y() < lo.y() || p.x() > hi.x() || p.y() > hi.y()) return false;
  }
  map->coarse.Update(fine, map->fine.Add(map_points_m, options_.smear_sigma_m));
  return true;
}

double CorrelativeScanMatcher::MatchReach(double scan_range_m) const {
  return scan_range_m + options_.search_window_m + 3.0 * options_.smear_sigma_m +
         2.0 * options_.resolution_m * std::max(1, options_.coarse_factor);
}

CorrelationMap CorrelativeScanMatcher::BuildMapFor(
    const std::vector<Eigen::Vector2f>& map_points_m,
    const std::vector<Eigen::Vector2f>& scan_points_m, const Pose2& guess) const {
  // The grid covers where the scan can land.
  double range = 0.0;
  for (const Eigen::Vector2f& p : scan_points_m) range = std::max(range, double(p.norm()));
  const Eigen::Vector2d half_box = Eigen::Vector2d::Constant(MatchReach(range));
  const Eigen::Vector2d g(guess.x, guess.y);
  return BuildMap(map_points_m, g - half_box, g + half_box);
}

MatchResult CorrelativeScanMatcher::Match(const std::vector<Eigen::Vector2f>& map_points_m,
                                          const std::vector<Eigen::Vector2f>& scan_points_m,
                                          const Pose2& guess, bool penalize,
                                          Covariance covariance) const {
  return Match(BuildMapFor(map_points_m, scan_points_m, guess), scan_points_m, guess, penalize,
               covariance);
}

MatchResult CorrelativeScanMatcher::Match(const CorrelationMap& map,
                                          const std::vector<Eigen::Vector2f>& scan_points_m,
                                          const Pose2& guess, bool penalize,
                                          Covariance covariance) const {
  const CorrelativeScanMatcherOptions& o = options_;
  MatchResult result;
  result.pose = guess;
  if (map.empty() || scan_points_m.empty()) return result;
  const LikelihoodGrid& fine = map.fine;
  // The map fixes the cell sizes (it may come from a matcher with other search settings).
  const double res = fine.resolution_m();
  const int factor = map.coarse.factor();
  const double coarse_res = factor * res;
  const Eigen::Vector2d g(guess.x, guess.y);

  // The scan thinned for each stage; stages with the same spacing share one filtering.
  std::vector<std::pair<double, std::vector<Eigen::Vector2f>>> thinned;
  thinned.reserve(3);  // one per stage: references to the entries stay valid
  auto thin = [&](double spacing_m) -> const std::vector<Eigen::Vector2f>& {
    if (spacing_m <= 0.0) return scan_points_m;
    for (const auto& [spacing, points] : thinned) {
      if (spacing == spacing_m) return points;
    }
    return thinned.emplace_back(spacing_m, VoxelFilter(scan_points_m, spacing_m)).second;
  };

  // Coarse: every angle of the window, translations in steps of factor fine cells.
  const std::vector<Eigen::Vector2f>& coarse_points = thin(o.coarse_point_spacing_m);
  const int half_c = std::max(0, static_cast<int>(std::ceil(o.search_window_m / coarse_res)));
  const int side_c = 2 * half_c + 1;
  const int n_coarse_angles =
      std::max(0, static_cast<int>(std::ceil(o.search_angle_rad / o.coarse_angle_step_rad)));
  const double coarse_norm =
      1.0 / (LikelihoodGrid::kMaxValue * static_cast<double>(coarse_points.size()));
  auto candidate = [&](int a, int i, int j, int sum) -> Candidate {
    const double response = sum * coarse_norm;
    const double dx = i * coarse_res, dy = j * coarse_res, dyaw = a * o.coarse_angle_step_rad;
    const double score = penalize ? response * Penalty(dx, dy, dyaw) : response;
    const bool at_edge = (half_c > 0 && (std::abs(i) == half_c || std::abs(j) == half_c)) ||
                         (n_coarse_angles > 0 && std::abs(a) == n_coarse_angles);
    return {score, response, guess.x + dx, guess.y + dy, guess.yaw + dyaw, at_edge, i, j, a};
  };
  std::vector<int> scores;
  // Every translation of heading a, in the order (j, i).
  auto heading = [&](int a, std::vector<Candidate>* out) {
    CoarseWindow(map, coarse_points, guess.yaw + a * o.coarse_angle_step_rad, g, half_c, &scores);
    for (int j = -half_c; j <= half_c; ++j) {
      for (int i = -half_c; i <= half_c; ++i) {
        out->push_back(candidate(a, i, j, scores[(j + half_c) * side_c + i + half_c]));
      }
    }
  };
  const size_t n_wanted = static_cast<size_t>(std::max(1, o.num_coarse_candidates));
  std::vector<Candidate> candidates;
  const bool exhaustive = !o.branch_and_bound || side_c < 2 * kBoundBlock;
  if (exhaustive) {
    candidates.reserve(static_cast<size_t>(2 * n_coarse_angles + 1) * side_c * side_c);
    for (int a = -n_coarse_angles; a <= n_coarse_angles; ++a) heading(a, &candidates);
  } else {
    candidates = BestCoarseCandidates(map, coarse_points, guess, half_c, n_coarse_angles,
                                      n_wanted, coarse_norm, o, candidate);
  }
  {
    // Ambiguity: the spread of the near-best coarse responses at the best coarse heading (the
    // first best in the order (a, j, i)).
    const Candidate top = *std::min_element(
        candidates.begin(), candidates.end(), [](const Candidate& l, const Candidate& r) {
          return std::tie(r.score, l.a, l.j, l.i) < std::tie(l.score, r.a, r.j, r.i);
        });
    std::vector<Candidate> at_top;
    if (exhaustive) {
      for (const Candidate& c : candidates) {
        if (c.a == top.a) at_top.push_back(c);
      }
    } else {
      heading(top.a, &at_top);
    }
    double norm = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (const Candidate& c : at_top) {
      if (c.score < top.score - o.covariance_response_drop) continue;
      const double dx = c.x - top.x, dy = c.y - top.y;
      norm += c.score;
      sxx += c.score * dx * dx;
      sxy += c.score * dx * dy;
      syy += c.score * dy * dy;
    }
    if (norm > 0.0 && top.score > 0.0) {
      const double floor_var = coarse_res * coarse_res / 12.0;
      result.coarse_covariance << std::max(floor_var, sxx / norm), sxy / norm, sxy / norm,
          std::max(floor_var, syy / norm);
      result.coarse_covariance /= top.score;
    }
  }
  // Principal directions of the coarse spread along which the window matches about equally
  // well everywhere: the variance of offsets -half_c .. half_c coarse steps, uniformly weighted,
  // is coarse_res^2 half_c (half_c + 1) / 3.
  std::vector<Eigen::Vector2d> unconstrained;
  if (penalize && o.unconstrained_spread_fraction > 0.0 && half_c > 0) {
    const double flat_var = coarse_res * coarse_res * half_c * (half_c + 1) / 3.0;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(result.coarse_covariance);
    for (int k = 0; k < 2; ++k) {
      if (eig.eigenvalues()(k) >= o.unconstrained_spread_fraction *
                                      o.unconstrained_spread_fraction * flat_var) {
        unconstrained.push_back(eig.eigenvectors().col(k));
      }
    }
  }
  // The pose with its translation along the unconstrained directions taken from the guess.
  auto constrained = [&](MatchResult r) {
    for (const Eigen::Vector2d& v : unconstrained) {
      const double along = v.dot(Eigen::Vector2d(r.pose.x - guess.x, r.pose.y - guess.y));
      r.pose.x -= along * v.x();
      r.pose.y -= along * v.y();
    }
    return r;
  };
  const size_t n_best = std::min(candidates.size(), n_wanted);
  // Equal scores rank by x, y, then yaw: the same order whatever order the list is in (the
  // branch and bound's is not the exhaustive search's).
  std::partial_sort(candidates.begin(), candidates.begin() + n_best, candidates.end(),
                    [](const Candidate& l, const Candidate& r) {
                      return std::tie(r.score, l.x, l.y, l.yaw) < std::tie(l.score, r.x, r.y, r.yaw);
                    });

  // Fine: the factor x factor fine translations each coarse candidate bounds, at fine angles.
  const int lo_f = -(factor / 2);
  const int side_f = factor;
  const int n_fine_angles =
      std::max(0, static_cast<int>(std::round(o.coarse_angle_step_rad / o.fine_angle_step_rad)));
  const std::vector<Eigen::Vector2f>& fine_points = thin(o.fine_point_spacing_m);
  const double fine_norm =
      1.0 / (LikelihoodGrid::kMaxValue * static_cast<double>(fine_points.size()));
  Candidate best{-1.0, 0.0, guess.x, guess.y, guess.yaw, false, 0, 0, 0};
  // Fine headings lie on one lattice, guess.yaw + n fine steps, and each candidate searches
  // n_fine_angles of them either side of the lattice heading nearest its coarse one.
  // Candidates of one translation block at neighbouring coarse headings (the usual top few)
  // overlap in half their headings: each (block, fine heading) is scored once. With a fine
  // step over twice the coarse one there is no fine search, only each coarse heading itself.
  const bool lattice = n_fine_angles > 0;
  const double fine_per_coarse = o.coarse_angle_step_rad / o.fine_angle_step_rad;
  std::vector<std::array<int, 3>> scored;
  scored.reserve(n_best * (2 * n_fine_angles + 1));
  for (size_t k = 0; k < n_best; ++k) {
    const Candidate& c = candidates[k];
    const int centre = static_cast<int>(std::lround(c.a * fine_per_coarse));
    for (int a = -n_fine_angles; a <= n_fine_angles; ++a) {
      const std::array<int, 3> key{c.i, c.j, centre + a};
      if (lattice) {
        if (std::find(scored.begin(), scored.end(), key) != scored.end()) continue;
        scored.push_back(key);
      }
      const double yaw = lattice ? guess.yaw + key[2] * o.fine_angle_step_rad : c.yaw;
      FineWindow(fine, fine_points, yaw, Eigen::Vector2d(c.x, c.y), lo_f, side_f, &scores);
      for (int j = 0; j < side_f; ++j) {
        for (int i = 0; i < side_f; ++i) {
          const double response = scores[j * side_f + i] * fine_norm;
          const double x = c.x + (lo_f + i) * res, y = c.y + (lo_f + j) * res;
          const double score =
              penalize ? response * Penalty(x - guess.x, y - guess.y, yaw - guess.yaw) : response;
          if (score > best.score) best = {score, response, x, y, yaw, c.at_edge, c.i, c.j, c.a};
        }
      }
    }
  }
  result.pose = {best.x, best.y, NormalizeAngle(best.yaw)};
  result.response = best.response;
  result.at_window_edge = best.at_edge;
  if (best.score <= 0.0) return result;
  auto refined = [&](MatchResult r) {
    if (o.refine) r.pose = Refine(fine, thin(o.refine_point_spacing_m), r.pose, o);
    return constrained(r);
  };
  if (covariance == Covariance::kSkip) return refined(result);

  // Covariance from the spread of near-best responses (Karto): positions at the best heading,
  // then headings at the best position, each weighted by its response.
  const double floor_score = best.score - o.covariance_response_drop;
  const int half_cov = factor;
  const int side_cov = 2 * half_cov + 1;
  FineWindow(fine, fine_points, best.yaw, Eigen::Vector2d(best.x, best.y), -half_cov, side_cov,
             &scores);
  double norm = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (int j = -half_cov; j <= half_cov; ++j) {
    for (int i = -half_cov; i <= half_cov; ++i) {
      const double dx = i * res, dy = j * res;
      double score = scores[(j + half_cov) * side_cov + i + half_cov] * fine_norm;
      if (penalize) score *= Penalty(best.x + dx - guess.x, best.y + dy - guess.y, best.yaw - guess.yaw);
      if (score < floor_score) continue;
      norm += score;
      sxx += score * dx * dx;
      sxy += score * dx * dy;
      syy += score * dy * dy;
    }
  }
  double saa = 0.0, anorm = 0.0;
  std::vector<int> single;
  const int n_cov_angles = 2 * n_fine_angles;
  for (int a = -n_cov_angles; a <= n_cov_angles; ++a) {
    const double da = a * o.fine_angle_step_rad;
    FineWindow(fine, fine_points, best.yaw + da, Eigen::Vector2d(best.x, best.y), 0, 1, &single);
    double score = single[0] * fine_norm;
    if (penalize) score *= Penalty(best.x - guess.x, best.y - guess.y, best.yaw + da - guess.yaw);
    if (score < floor_score) continue;
    anorm += score;
    saa += score * da * da;
  }
  // Weaker matches are less certain: Karto scales the spread by 1 / response.
  const double scale = 1.0 / best.score;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = std::max(o.min_position_variance_m2, sxx / norm * scale);
  cov(1, 1) = std::max(o.min_position_variance_m2, syy / norm * scale);
  cov(0, 1) = cov(1, 0) = sxy / norm * scale;
  // Keep the 2x2 block positive definite after flooring the diagonal.
  const double max_xy = 0.99 * std::sqrt(cov(0, 0) * cov(1, 1));
  cov(0, 1) = cov(1, 0) = std::clamp(cov(0, 1), -max_xy, max_xy);
  cov(2, 2) = std::max(o.min_yaw_variance_rad2, anorm > 0.0 ? saa / anorm * scale : 0.0);
  result.covariance = cov;
  return refined(result);
}

}  // namespace explore::slam
