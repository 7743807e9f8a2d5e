#pragma once
// Karto-style graph SLAM (thesis section 3.2): keyframes from odometry travel, correlative scan
// matching against a running buffer, near-chain links and loop closures, a Ceres pose graph,
// and an occupancy grid rebuilt from the optimised keyframes.

#include <vector>

#include "explore/grid/geometry.hpp"
#include "explore/grid/grid_map.hpp"
#include "explore/slam/keyframe_selector.hpp"
#include "explore/slam/occupancy_mapper.hpp"
#include "explore/slam/pose_graph.hpp"
#include "explore/slam/scan.hpp"
#include "explore/slam/scan_matcher.hpp"

namespace explore::slam {

/// Defaults of the wide, coarse matcher that proposes loop closures.
CorrelativeScanMatcherOptions DefaultLoopMatcherOptions();
/// Defaults of the narrow matcher (scans between keyframes, first match of keyframes and near chains).
CorrelativeScanMatcherOptions DefaultTrackingMatcherOptions();

struct SlamOptions {
  ScanPreprocessOptions scan;
  KeyframeSelectorOptions keyframes;
  /// Matches each keyframe against the running buffer and refines near-chain and loop matches.
  CorrelativeScanMatcherOptions sequential_matcher;
  /// Proposes loop closures in a wide window.
  CorrelativeScanMatcherOptions loop_matcher = DefaultLoopMatcherOptions();
  /// The narrow window: tracks non-keyframe scans on the running buffer's grid, and makes the
  /// first match of keyframes (sequential_narrow_first) and near chains. Its grid fields
  /// (resolution_m, coarse_factor, smear_sigma_m) are unused: the grids are the sequential
  /// matcher's.
  CorrelativeScanMatcherOptions tracking_matcher = DefaultTrackingMatcherOptions();
  PoseGraphOptions pose_graph;
  OccupancyMapperOptions mapper;
  /// Mounting pose of the laser in the robot (base) frame, metres and radians.
  Pose2 sensor_pose;

  /// Scans with fewer hit points are skipped (not keyframes).
  int min_scan_points = 20;
  /// The running buffer: the latest keyframes up to this much travel and this many keyframes.
  double scan_buffer_distance_m = 10.0;
  int scan_buffer_size = 70;
  /// The running buffer's grid is extended by each new keyframe and built again from the buffer
  /// only when it holds this many keyframes more than the buffer, when an optimisation moved
  /// the keyframes, or when a keyframe's points fall past its margin (0: built every keyframe).
  int scan_buffer_slack_keyframes = 10;
  /// The grid reaches this far past the buffer's points, room for the keyframes to come, metres.
  double scan_buffer_margin_m = 2.0;
  /// Matches every non-keyframe scan against the running buffer (a laser odometry between
  /// keyframes) so that CurrentPose() and the poses of those scans do not carry odometry drift.
  bool track_scans = true;
  /// Tracking matches below this response fall back to odometry.
  double min_tracking_response = 0.3;
  /// Sequential matches below this response fall back to odometry.
  double min_sequential_response = 0.1;
  /// Matches a keyframe in the tracking matcher's narrow window first and keeps that match when
  /// it reaches min_tracking_response away from the window's edge; the sequential matcher's wide
  /// search runs only otherwise. With track_scans the guess is a tracked pose moved by one scan
  /// of odometry, so the wide window is rarely needed.
  bool sequential_narrow_first = true;
  /// Covariance of such an odometry fallback edge: metres and radians (standard deviations).
  double odometry_translation_stddev_m = 0.1;
  double odometry_rotation_stddev_rad = 0.1;

  /// Links each keyframe to earlier chains it is already connected to through the graph within
  /// link_max_distance_m (Karto's near chains), when the match reaches link_min_response.
  bool link_near_chains = true;
  double link_max_distance_m = 1.5;
  double link_min_response = 0.6;
  /// Near chains shorter than this many keyframes are not matched.
  int link_min_chain_size = 5;
  /// At most this many near chains are matched per keyframe, the nearest ones, whether their
  /// matches pass or not (0: all, as Karto; negative is an error).
  /// Where the robot has crossed an area many times every keyframe there has several (6 on
  /// average in the simulated office), each a map build and a match, for constraints the
  /// nearest few already give.
  int link_max_chains = 0;
  /// A near-chain link whose match moves the keyframe more than this from its estimate
  /// (metres) optimises the graph, as a loop closure does. Karto optimises on loops only, so
  /// such a correction waits; meanwhile the graph's uncertainty, tightened by the link, gates
  /// out the true loops that would apply it, and the drift grows. 0: never (Karto).
  double link_optimize_min_correction_m = 0.0;

  /// Loop closure: chains of at least loop_min_chain_size keyframes within
  /// loop_search_max_distance_m (metres) that the graph does not already connect nearby.
  bool close_loops = true;
  double loop_search_max_distance_m = 4.0;
  int loop_min_chain_size = 10;
  /// Gates of the coarse match: response, and the larger standard deviation of its position
  /// covariance (metres); then the fine match's response.
  double loop_min_response_coarse = 0.35;
  double loop_max_position_stddev_coarse_m = 0.25;
  double loop_min_response_fine = 0.5;
  /// Consistency gate: a loop match must lie within this Mahalanobis distance (standard
  /// deviations, 3 dof) of the graph's current estimate, under the uncertainty of the current
  /// pose relative to the matched chain (the matched covariances of the graph's edges propagated
  /// along its most certain path) plus the match's own covariance. In buildings of repeated
  /// rooms and corridors the wide loop window also holds false matches metres away that score
  /// as well as a true one; 0 turns the gate off.
  double loop_max_mahalanobis = 3.5;
};

/// A keyframe: its scan, stamp and odometry; its pose lives in the graph under the same index.
struct Keyframe {
  double stamp_s = 0.0;  ///< seconds
  Pose2 odom_pose;       ///< odom -> base at the scan, metres and radians
  PointScan scan;        ///< robot frame
};

/// Where a scan sits relative to a keyframe: its map pose is the keyframe's (optimised) pose
/// composed with relative, for as long as the graph lives.
struct ScanReference {
  int keyframe = -1;  ///< keyframe index; -1 before the first keyframe
  Pose2 relative;     ///< metres, radians
};

/// Counters for logs and tests.
struct SlamStats {
  int scans = 0;              ///< scans given to AddScan
  int skipped_scans = 0;      ///< scans with too few valid points
  int keyframes = 0;
  int odometry_fallbacks = 0; ///< sequential matches below min_sequential_response
  int wide_sequential_matches = 0; ///< keyframes the narrow window did not settle
  int tracked_scans = 0;      ///< non-keyframe scans matched on the running buffer
  int tracking_fallbacks = 0; ///< tracking matches below min_tracking_response
  int near_chain_links = 0;
  int loop_closures = 0;
  int loop_attempts = 0;
  int loop_rejections = 0;    ///< loop matches that passed the response gates but not consistency
  int optimizations = 0;
  int near_chain_attempts = 0;///< near chains matched (links are those that passed)
  double last_response = 0.0; ///< response of the latest sequential match
  // Wall time by stage, seconds (profiling only).
  double tracking_s = 0.0;    ///< matching non-keyframe scans
  double sequential_s = 0.0;  ///< matching keyframes against the running buffer
  double near_chain_s = 0.0;  ///< matching near chains
  double loop_s = 0.0;        ///< loop proposals and their checks
  double optimize_s = 0.0;    ///< pose graph optimisations
  double local_map_s = 0.0;   ///< building and extending the running buffer's grid
  int local_map_builds = 0;   ///< the grid built from the running buffer (not extended)
};

/// The SLAM core. Not thread-safe; deterministic for the same input.
class Slam {
 public:
  explicit Slam(const SlamOptions& options = {});

  /// Processes one scan with the odometry pose odom -> base at its stamp (metres, radians).
  /// Returns true when the scan became a keyframe.
  bool AddScan(const LaserScan& scan, const Pose2& odom_pose);
  /// The same with the fields of a LaserScan spelled out (seconds, radians, metres).
  bool AddScan(double stamp_s, const Pose2& odom_pose, const std::vector<float>& ranges_m,
               double angle_min_rad, double angle_increment_rad, double range_min_m,
               double range_max_m);
  /// Forgets the graph, the map and the odometry history.
  void Reset();

  /// The correction map -> odom, metres and radians (identity before the first keyframe).
  Pose2 MapToOdom() const { return map_to_odom_; }
  /// The robot pose map -> base at the latest scan.
  Pose2 CurrentPose() const { return current_pose_; }
  /// The latest scan relative to the latest keyframe (itself when it became one).
  ScanReference LastScanReference() const { return last_reference_; }
  /// Optimised keyframe poses, map frame, in keyframe order.
  std::vector<Pose2> KeyframePoses() const;
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  const PoseGraph& graph() const { return graph_; }
  const SlamStats& stats() const { return stats_; }
  const SlamOptions& options() const { return options_; }

  /// Occupancy grid of all keyframes at their optimised poses (resolution in metres); between
  /// optimisations only the keyframes added since the last call are ray cast.
  grid::GridMap BuildMap(double resolution_m) const;

 private:
  void AddSequentialEdge(int id, const Pose2& guess);
  /// points (robot frame) on map around guess in the tracking matcher's narrow window, then in
  /// the sequential matcher's wide one when the narrow match is below min_response or its
  /// optimum lies at the window's edge; *wide (optional) tells whether the wide one ran.
  MatchResult MatchNarrowFirst(const CorrelationMap& map,
                               const std::vector<Eigen::Vector2f>& points, const Pose2& guess,
                               bool penalize, double min_response, bool* wide) const;
  /// The running buffer's grid after keyframe id: extended by id, or built again.
  void UpdateLocalMap(int id);
  void FinishScan(const Pose2& pose, const Pose2& odom_pose);
  /// Returns whether a link moved the keyframe more than link_optimize_min_correction_m.
  bool LinkNearChains(int id);
  bool CloseLoops(int id);
  /// Keyframes reachable from id through graph edges without leaving max_distance_m of it.
  std::vector<char> NearLinkedNodes(int id, double max_distance_m) const;
  /// Covariance of node to's pose (world frame, m^2 / rad^2) with node from held fixed, the
  /// edge covariances propagated along the path of least uncertainty through the graph.
  Eigen::Matrix3d RelativeCovariance(int from, int to) const;
  std::vector<int> RunningBuffer(int id) const;
  std::vector<Eigen::Vector2f> WorldPoints(const std::vector<int>& ids) const;
  int ClosestNode(const std::vector<int>& ids, const Pose2& pose) const;
  void AddMatchEdge(int from, int to, const Pose2& to_pose, const Eigen::Matrix3d& world_cov,
                    EdgeType type);

  SlamOptions options_;
  KeyframeSelector selector_;
  CorrelativeScanMatcher sequential_matcher_;
  CorrelativeScanMatcher loop_matcher_;
  CorrelativeScanMatcher tracking_matcher_;
  CorrelationMap local_map_;  // the running buffer after the latest keyframe
  int local_map_newest_ = -1;  // the newest keyframe in local_map_
  int local_map_size_ = 0;     // keyframes in local_map_
  bool local_map_stale_ = false;  // an optimisation moved keyframes since it was built
  PoseGraph graph_;
  std::vector<Keyframe> keyframes_;
  Pose2 map_to_odom_;
  Pose2 current_pose_;
  Pose2 last_odom_;
  bool has_last_odom_ = false;
  ScanReference last_reference_;
  SlamStats stats_;
  // The map's kept log-odds: a cache, so BuildMap stays const.
  mutable OccupancyMapper occupancy_;
};

}  // namespace explore::slam
