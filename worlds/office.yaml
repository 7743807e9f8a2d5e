# Test world office: 9.0 x 7.0 m. A 1.1 m corridor across the middle with three rooms
# north and three south behind 0.65 m doors, and a 1.0 m wide, 3 m long dead-end
# corridor off its south side.
image: office.png
resolution: 0.025
origin: [-0.275, -0.275, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
explore:
  completion_ratio: 0.95
  start_poses:
  - [0.8, 3.6, 0.0]
