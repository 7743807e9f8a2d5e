# True distance driven and angle turned by the simulated robot since its last reset
# (ground truth: for evaluation only).
Header header
float64 distance_m
float64 rotation_rad
