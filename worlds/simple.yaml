# Thesis simple training map (fig. 4.3), from world1.world: 5.9 x 3.9 m.
image: simple.png
resolution: 0.025
origin: [-5.543, -3.547798, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
explore:
  completion_ratio: 0.95
  start_poses:
  - [0.0, 0.0, 3.1416]
