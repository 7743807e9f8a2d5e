# Test world maze: 9.0 x 8.0 m. A 9 x 8 cell maze of 1.0 m pitch (0.9 m clear
# corridors) with eleven dead ends and one loop.
image: maze.png
resolution: 0.025
origin: [-0.275, -0.275, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
explore:
  completion_ratio: 0.95
  start_poses:
  - [0.5, 0.5, 0.0]
