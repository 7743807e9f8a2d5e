# explore_safety parameters (private namespace of the node; launch/explore.launch loads them).
# The safety layer is the last stage before the base: planner /cmd_vel_in -> here -> /cmd_vel.
# SI units; ranges in brackets. The hull comes from config/robot.yaml (/robot/footprint).
rate_hz: 20.0                 # output rate; every tick sends a command, zero when stopped [Hz] (0, inf)
frames:
  odom: odom                  # tf odom -> base is watched for staleness
  base: base_link
# Caps that override any planner (config/nav.yaml's TEB limits lie above them on purpose).
max_vel_x_mps: 0.5            # |vx| [m/s] [0, inf)
max_vel_y_mps: 0.5            # |vy|; 0 for a differential drive [m/s] [0, inf)
max_speed_mps: 0.5            # |(vx, vy)|, so a diagonal is not faster [m/s] [0, inf)
max_vel_theta_radps: 1.5      # |wz| [rad/s] [0, inf)
acc_lim_x_mps2: 0.8           # output rate limit on vx [m/s^2] (0, inf)
acc_lim_y_mps2: 0.7           # [m/s^2] (0, inf)
acc_lim_theta_radps2: 1.3     # [rad/s^2] (0, inf)
# Emergency stop: ~estop (std_msgs/Bool, true raises it) latches a zero command until the
# ~clear_estop service (std_srvs/Trigger). The speed is capped so that the robot comes to rest
# within estop_stop_distance_m: v * (1 / rate_hz) + v^2 / (2 base_decel_mps2) <= distance.
estop_stop_distance_m: 0.15   # [m] (0, inf)
base_decel_mps2: 1.6          # the base's braking at a zero command (the simulator's acc_lim_x) [m/s^2] (0, inf)
# Slow-down from the raw scan: in the corridor the hull sweeps along the commanded direction,
# the allowed speed falls linearly from max at slowdown_distance_m to zero at stop_distance_m
# (free distance from the hull). Turning in place is never blocked.
stop_distance_m: 0.12         # [m] [0, slowdown_distance_m)
slowdown_distance_m: 0.45     # [m] (stop_distance_m, inf)
corridor_margin_m: 0.03       # corridor = hull width + this on each side [m] [0, inf)
# Watchdog: a zero command while any input is older than its timeout (ROS time).
scan_timeout_s: 0.5           # /scan [s] (0, inf)
odom_timeout_s: 0.5           # /odom [s] (0, inf)
tf_timeout_s: 0.5             # newest tf odom -> base [s] (0, inf)
cmd_timeout_s: 0.5            # the planner's command (a dead planner stops the robot) [s] (0, inf)
