#include "explore/slam/scan_matcher.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <tuple>
#include <utility>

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

struct Candidate {
  double score;  // penalised response
  double response;
  double x, y, yaw;
  bool at_edge;  // on the outermost ring of coarse translations or angles
  int i, j, a;   // coarse translation (i, j) and heading a, in steps from the guess
};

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
  std::vector<int> scores;
  std::vector<Candidate> candidates;
  candidates.reserve(static_cast<size_t>(2 * n_coarse_angles + 1) * side_c * side_c);
  for (int a = -n_coarse_angles; a <= n_coarse_angles; ++a) {
    const double dyaw = a * o.coarse_angle_step_rad;
    CoarseWindow(map, coarse_points, guess.yaw + dyaw, g, half_c, &scores);
    for (int j = -half_c; j <= half_c; ++j) {
      for (int i = -half_c; i <= half_c; ++i) {
        const double response = scores[(j + half_c) * side_c + i + half_c] * coarse_norm;
        const double dx = i * coarse_res, dy = j * coarse_res;
        const double score = penalize ? response * Penalty(dx, dy, dyaw) : response;
        const bool at_edge = (half_c > 0 && (std::abs(i) == half_c || std::abs(j) == half_c)) ||
                             (n_coarse_angles > 0 && std::abs(a) == n_coarse_angles);
        candidates.push_back(
            {score, response, guess.x + dx, guess.y + dy, guess.yaw + dyaw, at_edge, i, j, a});
      }
    }
  }
  {
    // Ambiguity: the spread of the near-best coarse responses at the best coarse heading.
    const auto top = std::max_element(candidates.begin(), candidates.end(),
                                      [](const Candidate& l, const Candidate& r) {
                                        return l.score < r.score;
                                      });
    double norm = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (const Candidate& c : candidates) {
      if (c.yaw != top->yaw || c.score < top->score - o.covariance_response_drop) continue;
      const double dx = c.x - top->x, dy = c.y - top->y;
      norm += c.score;
      sxx += c.score * dx * dx;
      sxy += c.score * dx * dy;
      syy += c.score * dy * dy;
    }
    if (norm > 0.0 && top->score > 0.0) {
      const double floor_var = coarse_res * coarse_res / 12.0;
      result.coarse_covariance << std::max(floor_var, sxx / norm), sxy / norm, sxy / norm,
          std::max(floor_var, syy / norm);
      result.coarse_covariance /= top->score;
    }
  }
  const size_t n_best = std::min(candidates.size(), size_t(std::max(1, o.num_coarse_candidates)));
  // Ties keep the candidate closest to the start of the list (stable and deterministic).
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
    return r;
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
