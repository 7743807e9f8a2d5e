# Thesis complex training map (fig. 4.4), from world3.world: 8.0 x 4.0 m.
image: complex.png
resolution: 0.025
origin: [-7.7495, -3.73, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
explore:
  completion_ratio: 0.95
  start_poses:
  - [0.0, 0.0, 3.1416]
