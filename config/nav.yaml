# explore_nav parameters (private namespace of the node). SI units; ranges in brackets.
# The footprint comes from config/robot.yaml (/robot): TEB covers the L x W hull, corners included,
# with two circles at x = +-L/4 of radius hypot(L/4, W/2) (0.106 m for 0.22 x 0.18 m), and the
# costmap's inscribed radius is that radius, clearance measured to an obstacle cell's near edge, so
# the global planner crosses only cells the local planner drives with the robot along the path.
controller_frequency_hz: 10.0  # control cycles per second of ROS time (thesis: 10) (0, inf)
control_on_scan: false     # lockstep: one control cycle per /scan instead of the timer, acked (with the command) on ~command_ack
tf_wait_s: 0.5             # lockstep: wait this long (wall time) for the odometry (tf and /odom) and bumpers at a scan's stamp, then take the latest (otherwise the latest at once when the stamp's is not there yet) [s] [0, inf)
hold_between_goals: false  # lockstep, goals from a program (train.launch): sim time stands still from hold_after_result_s after a goal's result until the next goal or a simulator reset (topic sim_reset), as the in-process backend steps, so it does not run on while the decision node thinks; off for goals from rviz or tools that wait in sim time between goals
hold_after_result_s: 1.5   # ... after this much sim time: the decision node's map_wait_s, within which the map that scores the goal comes [s] [0, inf)
map_latency_s: 0.25        # lockstep: a /map reaches the costmap at the first scan this long after its stamp (the in-process backend does the same), not whenever its message happens to arrive [s] [0, inf)
replan_period_s: 1.0       # global replanning period while a goal is active [s] (0, inf)
stuck_timeout_s: 15.0      # abort "stuck" when the path length still to go (along the current plan:
stuck_min_progress_m: 0.1  #   a longer replan is no lack of progress) shrank by less than this within stuck_timeout_s [s], [m]
oscillation_timeout_s: 20.0  # abort "oscillation" when the robot stayed within oscillation_distance_m of one
oscillation_distance_m: 0.5  #   point this long (move_base's rule); 0 = never [s] [0, inf), [m] (0, inf)
goal_timeout_s: 120.0      # abort "timed_out" after this long on one goal, ROS time; 0 = never [s]
detour_factor: 0.0         # abort "detour" once the robot drove more than this x the goal's first plan plus
detour_slack_m: 10.0       #   detour_slack_m: plans through unknown space that grow as the map closes them show
                           #   progress along each new plan and can drive the whole goal timeout; chosen: 0 = never
                           #   (default behaviour unchanged) [1] [0, inf), [m] [0, inf)
collision_abort_s: 3.0     # abort "blocked" after the local plan is in collision this long [s]
escape_speed_mps: 0.1      # a footprint overlapping an obstacle backs away from it at this speed meanwhile; 0 = stand still [m/s] [0, inf)
bump_backoff_m: 0.1        # after a collision, the next goal first backs this far against the command that hit (at escape_speed_mps); 0 = off [m] [0, inf)
abort_on_bumper: true      # abort "collision" when /bumper reports contact (contact already there when a goal arrives counts once it has cleared)
contact_memory_s: 60.0     # a collision marks where the hull touched (the centre plus the inscribed radius along the command that hit) as an obstacle for this long, so later plans go around what the map lacks instead of into it again (costmap_2d's bumper layers); all forgotten when no plan exists with them (a mark in a passage about the hull's width seals it; move_base's costmap-clearing recovery), and at a simulator reset; 0 = off [s] [0, inf)
costmap_publish_period_s: 1.0  # ~costmap publishing period [s]
use_scan_obstacles: true   # mark the live scan's endpoints as obstacles (dynamic obstacles)
obstacle_range_m: 3.0      # ... only those this close to the laser (costmap_2d obstacle_range; the map holds far walls, TEB looks horizon_m ahead) [m] (0, inf)
goal_beyond_map_m: 15.0    # goals up to this far past the map edge plan through unknown space (the costmap grows) [m] [0, inf)
explored_goal_radius_m: 0.0  # > 0: a goal also succeeds ("target explored") once a new map shows its point known with no frontier cell within this: the view an exploration goal is for comes before the robot stands on it (explore_lite moves on as the frontiers change); 0 = drive every goal to its end, as the thesis [m] [0, inf)
frames:
  map: map
  odom: odom                     # scans are placed by odometry at their stamp under the latest map -> odom
  base: base_link
costmap:
  inflation_radius_m: 0.5        # decaying cost out to this distance (thesis inflation_dist 0.5) [m]
  cost_scaling_factor: 10.0      # decay rate of the inflation cost [1/m]
  occupied_threshold: 65         # /map values >= this are obstacles [0, 100]
  # The thesis plans through unknown space: its goals lie at or beyond the frontier, so a planner
  # that refuses unknown cells could reach none of them. A small cost still prefers known free space.
  unknown_is_traversable: true
  unknown_cost: 20               # cost of an unknown cell [0, 252]
  unknown_padding_m: 2.0         # unknown space around /map, so goals just past a SLAM map plan [m]
global_planner: astar          # astar (exact, default) | ompl (InformedRRT*, for comparison)
ompl:
  time_budget_s: 0.2             # planning time; the best path found is used [s]
  range_m: 0.5                   # longest tree edge [m]
  check_resolution_m: 0.025      # collision checks along edges [m]
  max_cost: 200                  # costlier cells (of 252) count as obstacles
astar:
  cost_factor: 3.0               # step cost = length * (1 + cost_factor * cell_cost / 252), >= 0
  start_escape_radius_m: 0.5     # a start in collision escapes to a free cell this close [m]
  goal_tolerance_m: 0.5          # a goal in collision or unknown moves to a reachable cell this close [m]
  goal_clearance_m: 0.25         # a goal nearer a wall moves (within goal_clearance_radius_m, in sight) to a cell
                                 #   this clear: TEB keeps its footprint circles (0.106 m) min_obstacle_dist_m
                                 #   (0.2 m) off walls, so the robot cannot stand closer; a cell less
                                 #   than that because SLAM maps draw walls about a cell thicker (a
                                 #   goal 0.3 m off a real wall must not move); 0 = off [m]
  goal_clearance_radius_m: 0.2   # ... at most this far: the controller's xy_goal_tolerance_m, so that
                                 #   arriving there is arriving at the goal [m]
  max_expansions: 0              # 0 = unlimited
  time_budget_s: 0.5             # wall-clock budget per plan [s]
smoother:
  resample_step_m: 0.1           # spacing of the smoothed global path [m]
teb:                             # thesis values where the thesis gives them (section 3.4)
  holonomic: true                # mecanum base; false = differential drive
  max_vel_x_mps: 1.0
  max_vel_x_backwards_mps: 1.0
  max_vel_y_mps: 1.0
  max_speed_mps: 1.0             # cap on the combined speed: no faster diagonally
  max_vel_theta_radps: 3.1
  acc_lim_x_mps2: 0.8
  acc_lim_y_mps2: 0.7
  acc_lim_theta_radps2: 1.3
  dt_ref_s: 0.3
  dt_hysteresis_s: 0.1
  min_samples: 3
  max_samples: 60
  horizon_m: 3.0                 # band length along the global path [m]
  progress_window_m: 0.6         # each band pose follows the path near its share of progress [m]
  min_obstacle_dist_m: 0.2       # footprint-to-obstacle distance kept [m]
  inflation_dist_m: 0.5          # soft extra clearance [m]
  weight_path: 2.0
  weight_obstacle: 100.0
  weight_inflation: 0.5
  weight_velocity: 50.0
  weight_acceleration: 5.0
  weight_time: 1.0
  weight_kinematics_nh: 1000.0   # differential drive only
  weight_kinematics_forward: 5.0 # differential drive only
  penalty_epsilon: 0.05          # margin inside velocity/acceleration bounds
  max_iterations: 8              # Ceres iterations per cycle
  time_budget_s: 0.008           # solver wall time per cycle; 0 = iteration limit only [s]
  collision_check_poses: 5       # band poses checked before a command is sent
  control_lookahead_s: 0.2       # the command follows the band over this much time [s]
  xy_goal_tolerance_m: 0.2       # thesis xy_goal_tolerance [m]
  yaw_goal_tolerance_rad: 0.2    # [rad]
  goal_max_speed_mps: 0.15       # arrived only when slower than this: no overshoot by braking [m/s]
