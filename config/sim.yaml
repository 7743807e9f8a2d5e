# explore_sim parameters (private namespace of the node). SI units; ranges in brackets.
real_time_factor: 0.0     # 0 = lockstep, as fast as consumers allow; > 0 = that multiple of real time [0, inf)
physics_rate_hz: 80.0     # physics steps per simulated second; a whole multiple of the lidar rate [Hz]
odom_rate_hz: 40.0        # /odom and tf odom->base_link rate, simulated time [Hz]
bin_size_m: 0.5           # bin edge of the lidar ray-casting grid; speed only, results are exact [m]
start_mode: ""            # "" world default | fixed | list | random (random: free pose with clearance)
start_clearance_m: 0.25   # free distance around the hull for random start poses [m]
unknown_is_obstacle: true # unknown cells of the world image are solid
seed: 0                   # seeds lidar noise, odometry drift and random starts
lockstep_ack_topics: []   # std_msgs/Header topics; in lockstep each scan waits for every ack stamp >= it
lockstep_command_topic: "" # geometry_msgs/TwistStamped ack that also carries the command in force after its stamp (explore_nav's ~command_ack); that node's /cmd_vel is then not read (others' is)
lockstep_ack_timeout_s: 5.0  # wall seconds to wait for an ack before continuing with a warning [s]
min_scan_subscribers: 0   # the simulator starts once /scan has this many subscribers (and, in lockstep, every ack topic a publisher)
reset_services: []        # std_srvs/Empty services called within ~reset, before the next step: a SLAM starts over exactly with the episode (a client calling it after the reset races the scans)
frames:
  world: world            # ground-truth frame of /ground_truth
  odom: odom
  base: base_link
  laser: laser_link
  map: map               # only with fake_localization
motion:                   # physical limits of the base (the planner's limits in nav.yaml lie within)
  max_vel_x_mps: 1.0      # [m/s]
  max_vel_y_mps: 1.0      # [m/s]
  max_vel_theta_radps: 3.1  # [rad/s]
  acc_lim_x_mps2: 1.6     # [m/s^2]
  acc_lim_y_mps2: 1.4     # [m/s^2]
  acc_lim_theta_radps2: 2.6 # [rad/s^2]
  cmd_timeout_s: 0.5      # stop when no /cmd_vel for this long, simulated time [s]
odometry:                 # drift: Gaussian errors proportional to each step's executed motion
  trans_stddev_per_m: 0.02  # translation error per metre travelled [m/m]
  rot_stddev_per_rad: 0.02  # heading error per radian turned [rad/rad]
  rot_stddev_per_m: 0.01    # heading error per metre travelled [rad/m]
fake_localization: false  # testing without SLAM: publish the world as /map and the exact tf map->odom
