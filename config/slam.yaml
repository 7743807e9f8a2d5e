# explore_slam / slam_eval parameters: Karto-style graph SLAM (src/slam, thesis section 3.2).
# One set for every log and the simulator. SI units; the unit is in each name and comment.
# Keys equal the fields of explore::slam::SlamOptions; an unknown key is an error.
# The laser's mounting pose is not here: it comes from tf (bags) or config/robot.yaml (simulator).

scan:                             # preprocessing (NaN, -inf, short readings dropped)
  min_range_m: 0.1                # shorter readings are dropped (also below the sensor's range_min) [m]
  max_range_m: 30.0               # longer returns are not used as endpoints, only clear free space [m]
  miss_range_m: 5.0               # no-return (+inf, >= range_max) and too-long beams clear free space this far [m]
  decimation: 1                   # keep every n-th beam [-]

keyframes:                        # open_karto's defaults
  min_travel_distance_m: 0.2      # new keyframe after this much odometry travel [m]
  min_travel_heading_rad: 0.1745  # ... or this much turning (10 deg) [rad]

min_scan_points: 20               # scans with fewer hit points are skipped [-]
scan_buffer_distance_m: 10.0      # running buffer: latest keyframes up to this much travel [m]
scan_buffer_size: 70              # ... and at most this many keyframes [-]
scan_buffer_slack_keyframes: 10   # its grid is extended per keyframe, built again once it holds this many more than the buffer (or after an optimisation) [-]
scan_buffer_margin_m: 2.0         # the grid reaches this far past the buffer's points, room for new keyframes [m]
track_scans: true                 # match every non-keyframe scan on the running buffer (laser odometry)
min_tracking_response: 0.3        # tracking matches below this fall back to odometry [0-1]
min_sequential_response: 0.1      # keyframe matches below this fall back to odometry [0-1]
sequential_narrow_first: true     # match a keyframe in the tracking window first; the wide window only when that is weak (< min_tracking_response) or at its edge
odometry_translation_stddev_m: 0.1   # covariance of such an odometry edge, translation [m]
odometry_rotation_stddev_rad: 0.1    # ... rotation [rad]

link_near_chains: true            # Karto's near chains: link to earlier chains the graph already reaches nearby
link_max_distance_m: 1.5          # search radius for near chains [m]
link_min_response: 0.6            # accept a near-chain match above this response [0-1]
link_min_chain_size: 5            # shortest near chain that is matched [keyframes]
# A near-chain link that moves its keyframe more than this optimises the graph, as a loop does.
# Karto optimises on loops only: the links' corrections wait, the links tighten the graph's
# uncertainty, and the consistency gate below then refuses the true loops that would apply them,
# so in the maze the drift grew to 0.85 m. `slam_eval --world maze` (6 x 40 random decisions):
# mean pose error 0.052 -> 0.029 m, worst 0.39 -> 0.25 m; complex and office unchanged; the
# logs: Intel 0.0189 -> 0.0185 m, FR079 and MIT unchanged. 0 = never (Karto).
link_optimize_min_correction_m: 0.05  # [m] [0, inf)
link_max_chains: 2                # near chains matched per keyframe, nearest first; 0 = all (Karto); in a much-crossed area a keyframe has several, each a map build and a match [-]

close_loops: true
loop_search_max_distance_m: 4.0   # loop candidates: keyframes this close to the current pose [m]
loop_min_chain_size: 10           # shortest candidate chain [keyframes]
loop_min_response_coarse: 0.35    # coarse (wide window) match gate [0-1]
loop_max_position_stddev_coarse_m: 0.25  # ambiguity gate: largest std dev of the coarse response spread [m]
loop_min_response_fine: 0.5       # fine match gate [0-1]
# Consistency gate: a loop match must lie within this Mahalanobis distance of the graph's own
# estimate, under the pose uncertainty relative to the chain propagated through the graph plus
# the match's covariance; it refuses the false matches metres away in repeated rooms (the
# complex world, FR079's doors). 3.5 (chi-square, 3 dof: a true loop is refused with p = 0.7%):
# the loops accepted on the Intel, FR079 and MIT logs and in the simulated worlds lie within 2.3;
# a false match 1.4 m off in the maze at 4.8 passed the old 5.0 and broke the map. 0 = off.
loop_max_mahalanobis: 3.5         # [std devs]

sequential_matcher:               # keyframe vs running buffer; also refines near-chain and loop matches
  search_window_m: 0.3            # half-width of the translation window [m]
  search_angle_rad: 0.349         # half-width of the angular window (20 deg) [rad]
  resolution_m: 0.02              # fine likelihood grid cell [m]
  coarse_factor: 4                # coarse step = 4 fine cells; its grid bounds the 4 x 4 fine cells around each [-]
  coarse_angle_step_rad: 0.00873  # coarse angular step (0.5 deg) [rad]
  fine_angle_step_rad: 0.00175    # fine angular step (0.1 deg) [rad]
  smear_sigma_m: 0.03             # Gaussian smear of map points in the grid [m]
  coarse_point_spacing_m: 0.05    # coarse search uses one scan point per cell of this size [m]
  fine_point_spacing_m: 0.05      # fine lattice search too (the refinement fits every point) [m]
  num_coarse_candidates: 6        # best coarse poses searched again finely [-]
  distance_penalty_gain: 0.2      # Karto's distance penalty: 1 - gain d^2 / variance [-]
  distance_variance_penalty_m2: 0.3   # [m^2]
  min_distance_penalty: 0.5       # [-]
  angle_penalty_gain: 0.2         # Karto's angle penalty: 1 - gain a^2 / variance [-]
  angle_variance_penalty_rad2: 0.35   # [rad^2]
  min_angle_penalty: 0.9          # [-]
  covariance_response_drop: 0.1   # poses within this of the best response form the covariance [0-1]
  # A direction of translation along which the near-best poses spread over this fraction of the
  # window (a window that fits equally well everywhere) keeps the prediction's translation: in a
  # corridor longer than twice the laser's 10 m reach the matches followed the ripples of the
  # map's point pattern back to the last keyframes and the pose stopped while the robot drove on
  # (DungeonMap img_9994: 5.3 m off after one corridor). slam_eval --world, 2 x 40 random
  # decisions: img_9994 worst error 6.35 -> 0.10 m, img_9937 0.67 -> 0.13 m, img_9900 unchanged;
  # 6 x 40: maze mean 0.0295 -> 0.0291 m, office identical; the logs: Intel 0.0185 -> 0.0188 m,
  # FR079 0.0418 -> 0.0418 m, MIT 0.0295 -> 0.0296 m (0.8: Intel 0.0193 m). 0 = off (Karto).
  unconstrained_spread_fraction: 0.9  # [0, 1]
  min_position_variance_m2: 1.0e-4    # variance floor, position [m^2]
  min_yaw_variance_rad2: 3.0e-6       # variance floor, heading [rad^2]
  refine: true                    # sub-cell least-squares fit on the bicubic-interpolated grid
  refine_translation_weight: 2.0  # keeps the fit near the lattice optimum [1/m]
  refine_rotation_weight: 5.0     # [1/rad]
  refine_max_iterations: 10       # [-]
  refine_step_tolerance: 1.0e-3   # the fit (ceres::TinySolver) stops at a step below this, in grid cells and fine angle steps [-]
  refine_point_spacing_m: 0.0     # the fit uses one scan point per cell of this size; 0 = every point [m]

loop_matcher:                     # wide, coarse search that proposes loop closures
  search_window_m: 4.0            # [m]
  search_angle_rad: 0.349         # [rad]
  resolution_m: 0.05              # [m]
  coarse_factor: 3                # [-]
  coarse_angle_step_rad: 0.01745  # 1 deg [rad]
  fine_angle_step_rad: 0.00436    # 0.25 deg [rad]
  smear_sigma_m: 0.05             # [m]
  coarse_point_spacing_m: 0.1     # [m]
  num_coarse_candidates: 6        # [-]
  covariance_response_drop: 0.1   # [0-1]
  refine: false                   # the sequential matcher refines accepted loop proposals
  branch_and_bound: true          # exact: the candidates of scoring every translation, from only the blocks of translations that can beat them (FR079: loop stage 4.9 -> 3.6 s)

tracking_matcher:                 # non-keyframe scans; uses the sequential matcher's grid
  fine_point_spacing_m: 0.05      # [m]
  search_window_m: 0.1            # [m]
  search_angle_rad: 0.0873        # 5 deg [rad]
  coarse_angle_step_rad: 0.00873  # [rad]
  fine_angle_step_rad: 0.00175    # [rad]
  num_coarse_candidates: 6        # as many as the sequential matcher: the keyframes' narrow-first match uses these, and with 3 the flat optima of long corridors drifted (maze: 0.071 m mean error over 6 x 40 decisions, 0.042 with 6) [-]
  unconstrained_spread_fraction: 0.9  # as the sequential matcher [0, 1]
  refine: true
  refine_point_spacing_m: 0.03    # the fit on one point per 3 cm cell: 10% off the core backend's wall time at 720 beams; Kümmerle errors Intel 0.0185 -> 0.0189 m, FR079 0.0413 -> 0.0418 m, MIT 0.0293 -> 0.0295 m (at 0.05: 0.0194 / 0.0415 / 0.0300) [m]

pose_graph:
  max_iterations: 20              # Levenberg-Marquardt iterations per optimisation (warm started) [-]
  loop_huber_scale: 1.0           # Huber loss on loop and near-chain edges, in std devs; 0 = off [-]
  function_tolerance: 1.0e-6      # relative cost decrease that ends an optimisation [-]

mapper:                           # occupancy grid by log-odds ray casting
  hit_log_odds: 0.85              # endpoint cell (p = 0.7) [-]
  miss_log_odds: -0.4             # traversed cell (p = 0.4) [-]
  min_log_odds: -2.0              # clamp [-]
  max_log_odds: 3.5               # clamp [-]
  free_log_odds_threshold: 0.0    # below: free (0); above: occupancy probability 1..100 [-]
  padding_m: 0.5                  # unknown border around the observed area [m]

# explore_slam node only (slam_eval ignores these)
map_update_interval_s: 1.0        # /map is rebuilt at most this often, and only after new keyframes [s]
map_resolution_m: 0.05            # /map cell size [m]
transform_publish_period_s: 0.05  # tf map->odom is also republished this often; 0 = only per scan [s]
frames:
  map: map
  odom: odom
  base: base_link
