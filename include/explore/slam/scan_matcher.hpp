#pragma once
// Correlative scan matching (Olson 2009, Karto): exhaustive search of a window of poses on a
// likelihood grid, coarse then fine, with an optional continuous refinement.

#include <vector>

#include <Eigen/Core>

#include "explore/grid/geometry.hpp"
#include "explore/slam/likelihood_grid.hpp"

namespace explore::slam {

struct CorrelativeScanMatcherOptions {
  /// Half-width of the square translation window around the guess, metres.
  double search_window_m = 0.3;
  /// Half-width of the angular window around the guess, radians.
  double search_angle_rad = 0.349;
  /// Cell size of the fine likelihood grid, metres.
  double resolution_m = 0.02;
  /// The coarse search steps coarse_factor fine cells; its grid holds the maximum of the
  /// coarse_factor x coarse_factor fine cells around each cell (CoarseGrid), so that the fine
  /// search of coarse_factor x coarse_factor cells per candidate misses no translation.
  int coarse_factor = 4;
  /// Angular step of the coarse search, radians.
  double coarse_angle_step_rad = 0.00873;
  /// Angular step of the fine search, radians: headings guess + n steps, round(coarse / fine)
  /// of them either side of the one nearest each coarse candidate's heading.
  double fine_angle_step_rad = 0.00175;
  /// Standard deviation of the Gaussian smear of map points in the grid, metres.
  double smear_sigma_m = 0.03;
  /// The coarse search uses the scan thinned to one point per cell of this size (0: all), metres.
  double coarse_point_spacing_m = 0.05;
  /// The fine lattice search and its covariance use the scan thinned to one point per cell of
  /// this size (0: all); the refinement always fits every point, metres.
  double fine_point_spacing_m = 0.0;
  /// Best coarse poses searched again at fine resolution.
  int num_coarse_candidates = 6;
  /// Karto's penalty for straying from the guess: response *= max(min_distance_penalty,
  /// 1 - distance_penalty_gain * d^2 / distance_variance_penalty_m2), d in metres.
  double distance_penalty_gain = 0.2;
  double distance_variance_penalty_m2 = 0.3;  ///< metres^2
  double min_distance_penalty = 0.5;
  /// The same for the heading: max(min_angle_penalty, 1 - gain * a^2 / variance), a in radians.
  double angle_penalty_gain = 0.2;
  double angle_variance_penalty_rad2 = 0.35;  ///< radians^2
  double min_angle_penalty = 0.9;
  /// Poses whose response is within this of the best one make up the covariance estimate.
  double covariance_response_drop = 0.1;
  /// With the guess a prediction (penalize), a direction of translation along which the poses
  /// within covariance_response_drop of the best spread over this fraction of the window or
  /// more (coarse_covariance's principal variance >= fraction^2 x the variance of a window that
  /// matches equally well everywhere) carries no information: along it the pose stays the
  /// guess's. In a corridor longer than the laser's reach the response along it is flat but for
  /// ripples of the map's point pattern, which the best pose follows back to where the last
  /// keyframes were taken: the estimate stops while the robot drives on. 0 = off (Karto).
  double unconstrained_spread_fraction = 0.0;
  /// Floors of the estimated variances: metres^2 and radians^2.
  double min_position_variance_m2 = 1e-4;
  double min_yaw_variance_rad2 = 3e-6;
  /// Refines the best lattice pose by a least-squares fit of the scan on the bicubic-interpolated
  /// grid (sub-cell accuracy).
  bool refine = true;
  /// Weights that keep the refinement near the lattice pose: per metre and per radian, relative
  /// to a unit weight for the whole scan's mismatch.
  double refine_translation_weight = 2.0;
  double refine_rotation_weight = 5.0;
  int refine_max_iterations = 10;
  /// The refinement stops when a step is below this, in cells of the grid and fine angle steps
  /// (relative to the step from the lattice pose: ceres::TinySolver's parameter tolerance).
  double refine_step_tolerance = 1e-3;
  /// The refinement fits the scan thinned to one point per cell of this size (0: all), metres.
  double refine_point_spacing_m = 0.0;
  /// Windows of 16 or more coarse translations a side (the loop matcher's) are searched by
  /// branch and bound: blocks of translations bounded from max-pooled grids, only those that can
  /// beat the num_coarse_candidates-th best scored. The result is that of scoring every
  /// translation, which false does (the reference).
  bool branch_and_bound = true;
};

/// Outcome of one match.
struct MatchResult {
  Pose2 pose;             ///< best robot pose, world frame (metres, radians)
  double response = 0.0;  ///< mean likelihood of the scan points at the best lattice pose, [0, 1]
  /// Covariance of (x, y, yaw) in the world frame from the spread of the responses, m^2 / rad^2;
  /// the identity where the match was told to skip it (Covariance::kSkip).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  /// Covariance of (x, y) from the spread of the coarse responses over the whole window, at the
  /// best coarse heading: large when the window holds several good matches (a corridor), m^2.
  Eigen::Matrix2d coarse_covariance = Eigen::Matrix2d::Identity();
  /// The best pose came from the outermost coarse translations or angles of the window: the
  /// true optimum may lie outside it.
  bool at_window_edge = false;
};

/// The fine likelihood grid of a set of map points and its coarse bound, built once and matched
/// against many times (the scans between two keyframes).
struct CorrelationMap {
  LikelihoodGrid fine;
  CoarseGrid coarse;
  bool empty() const { return fine.empty(); }
};

/// Whether a match computes MatchResult::covariance: a tracked scan or a loop proposal does not
/// use it, and its windows cost about a tenth of the match.
enum class Covariance { kCompute, kSkip };

/// Matches a scan against a set of map points. Deterministic and stateless between calls.
class CorrelativeScanMatcher {
 public:
  explicit CorrelativeScanMatcher(const CorrelativeScanMatcherOptions& options)
      : options_(options) {}

  /// Grids of map_points_m (world frame, metres) over the part of [min_m, max_m] (metres) that
  /// the points can influence, at this matcher's resolution and smear.
  /// margin_m (metres) grows the grids past the points (still within the box), room for
  /// ExtendMap.
  CorrelationMap BuildMap(const std::vector<Eigen::Vector2f>& map_points_m,
                          const Eigen::Vector2d& min_m, const Eigen::Vector2d& max_m,
                          double margin_m = 0.0) const;

  /// How far from the guess a match of a scan reaching scan_range_m from the robot can touch the
  /// map (the window, the smear and the coarse level's border), metres.
  double MatchReach(double scan_range_m) const;

  /// The map of map_points_m (world frame, metres) that a match of scan_points_m (robot frame,
  /// metres) around guess in this matcher's window can reach.
  CorrelationMap BuildMapFor(const std::vector<Eigen::Vector2f>& map_points_m,
                             const std::vector<Eigen::Vector2f>& scan_points_m,
                             const Pose2& guess) const;

  /// Adds map points (world frame, metres) to a map this matcher built. Returns false and leaves
  /// the map as it was when a point's smear would reach past the grids: build it again then.
  bool ExtendMap(CorrelationMap* map, const std::vector<Eigen::Vector2f>& map_points_m) const;

  /// Matches scan_points_m (robot frame, metres) on a prebuilt map around guess; see below.
  MatchResult Match(const CorrelationMap& map, const std::vector<Eigen::Vector2f>& scan_points_m,
                    const Pose2& guess, bool penalize,
                    Covariance covariance = Covariance::kCompute) const;

  /// The pose of scan_points_m (robot frame, metres) that best explains map_points_m (world
  /// frame, metres), searched in the window around guess; with penalize, responses far from the
  /// guess are discounted. A response of 0 means nothing overlapped.
  MatchResult Match(const std::vector<Eigen::Vector2f>& map_points_m,
                    const std::vector<Eigen::Vector2f>& scan_points_m, const Pose2& guess,
                    bool penalize, Covariance covariance = Covariance::kCompute) const;

  const CorrelativeScanMatcherOptions& options() const { return options_; }

 private:
  double Penalty(double dx_m, double dy_m, double dyaw_rad) const;
  /// How far past the points the grids reach (the smear and the coarse level's border), metres.
  double SmearReach() const;

  CorrelativeScanMatcherOptions options_;
};

}  // namespace explore::slam
