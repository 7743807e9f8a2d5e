# The robot: geometry and sensors of the thesis's omnidirectional mecanum robot (thesis 4.2.3,
# figures 4.5-4.9). The one source for the URDF (urdf/explore_robot.urdf.xacro), the simulator,
# the SLAM and the planners: launch files load it into the /robot namespace, the Python core
# reads it with explore.config. base_link frame, REP 103 (x forward, y left), SI units.
footprint:
  length_m: 0.16          # body extent along x [m], default 0.16
  width_m: 0.12           # body extent along y [m], default 0.12
  bumper_offset_m: 0.11   # front bumper at x = +0.11, rear at x = -0.11 [m]
  bumper_width_m: 0.18    # bumper extent along y [m]; body + bumpers form the 0.22 x 0.18 m hull
lidar:
  mount_x_m: 0.04         # laser_link origin in base_link [m]
  mount_y_m: 0.0          # [m]
  mount_z_m: 0.089        # [m]
  mount_yaw_rad: 0.0      # [rad]
  num_beams: 720          # beams per scan
  fov_rad: 6.283185307179586  # angular span [rad]; 2 pi = full circle, no repeated beam
  min_range_m: 0.10       # closer returns read -inf (REP 117) [m]
  max_range_m: 10.0       # farther surfaces read +inf (REP 117) [m]
  rate_hz: 8.0            # scans per second of simulated time [Hz]
  range_noise_stddev_m: 0.01  # Gaussian range noise, standard deviation [m]
wheels:                   # visual only: the simulator moves the base holonomically
  radius_m: 0.03          # [m]
  width_m: 0.025          # [m]
  x_offset_m: 0.055       # wheel centres at x = +-0.055 [m]
  y_offset_m: 0.0725      # and y = +-0.0725 [m]
