# Test world hall: 10.0 x 8.2 m. An L-shaped open hall (7 x 7 m plus a 3 x 3.5 m
# wing) with four 0.4 m pillars, a 1.35 x 1.2 m alcove in the north wall and one
# side room (2.9 x 3.4 m) behind a 0.65 m door.
image: hall.png
resolution: 0.025
origin: [-0.275, -0.275, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
explore:
  completion_ratio: 0.95
  start_poses:
  - [3.5, 1.0, 1.5708]
