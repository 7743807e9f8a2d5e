# The decision module (thesis section 3.3): state, actions, rewards, learner. Read by
# explore.decision.config.load_agent_config; a key not listed here is an error. Each value says
# its unit and where it comes from: a thesis table/equation, or "chosen" with the reason.
network: thesis_cnn          # thesis_cnn (tables 3.2-3.3) | resnet (residual extractor, 4.4.3) | qmap (fully convolutional, any map size)
seed: 0                      # seeds network init, epsilon-greedy and replay sampling

grid:
  occupied_threshold: 50     # OccupancyGrid value >= this is an obstacle, 0..49 free [percent]; chosen: p >= 0.5 is more likely occupied than free

state:                       # network input (3.3.4 (1), 4.4.3, 4.4.4)
  input_size_px: 64          # side of the square input [px]; chosen: 0.2 m/px over the window, a 0.65 m door is 3 px, thesis_cnn FC1 64*16*16 inputs (CPU-trainable)
  window_size_m: [12.8, 12.8]  # metric extent the input and the action grid cover [m]; chosen: holds every shipped world (hall 10.6 x 8.8 m); set to a world's size to reproduce the thesis's single-map input
  window_follows_robot: false  # after each decision the window moves to the robot by whole action spacings; false = centred on the start for the episode (the thesis's fixed map)
  pose_radius_m: 0.2         # robot disc in the pose channel [m]; chosen: the hull's 0.22 m length rounded to one pixel
  history_channel: false     # previous-positions channel (4.4.3); false = the thesis's 3 input channels (table 3.2)
  history_length: 10         # previous positions drawn; chosen: thesis gives none, enough to cover a roaming loop
  history_radius_m: 0.4      # disc around each previous position [m]; chosen: one action spacing ("neighbourhood of the last position", 4.4.3)

actions:                     # action grid (3.3.2, eq. 3.3, 3.16, 3.17), validity (eq. 3.10)
  spacing_m: 0.4             # T_width = T_height [m]; chosen: thesis gives none; 2 points across a 0.9 m corridor, 32 x 32 = 1024 actions, every 2nd input pixel
  obstacle_clearance_m: 0.15 # targets closer to an occupied cell are "in the obstacle" [m]; chosen: the hull's half-diagonal is 0.142 m
  frontier_radius_m: 0.4     # unknown targets within this of a frontier are valid (4.4.3) [m]; chosen: >= half the action cell's diagonal (0.28 m) so each frontier has an eligible point; 0 = thesis 3.3 rule
  mask_invalid: false        # mask invalid actions when acting; false = thesis (learned from the -1 rewards)
  frontier_targets_only: false # with mask_invalid: act only on valid targets within frontier_radius_m of a frontier (of a long one first, see frontier_min_size_m; all valid ones when none is); chosen: off = thesis
  spent_gain_nat_m2: 0.1     # a goal reached this episode that revealed less is not valid again (greedy policies loop between such goals otherwise) [nat m^2]; chosen: 40 cells of 0.05 m turned from unknown to known, 1/10 of what the least useful informative step gains; 0 = off (thesis)
  frontier_min_size_m: 0.0   # with frontier_targets_only: frontier clusters (8-connected) at least this long come first, shorter ones only when no target is near a long one [m]; walls drawn with gaps border unknown space no robot enters in short frontiers; chosen: 0 = every frontier cell (the shipped generalist acts with 0.75, explore_lite's min_frontier_size)
  failed_goal_radius_m: 0.0  # a goal whose navigation failed spends the action points this close for the episode (explore_lite's blacklist) [m]; training ends episodes on failure, so only evaluation and deployment see it; chosen: 0 = off (thesis; the shipped generalist acts with 0.5, the frontier baseline's blacklist_radius_m)
  frontier_targets_known: false # with frontier_targets_only: unknown targets (valid by frontier_radius_m) are not frontier targets (behind a wall's gap no path leads to them); chosen: off
  distance_cost_per_m: 0.0   # acting greedily, rank targets by Q - this x the path length to them through known free space [1/m]; the Q-map cannot see the robot from a target beyond its receptive field; learning never sees it; chosen: 0 = off (thesis)

reward:                      # eq. 3.5-3.12
  kind: entropy              # entropy (eq. 3.8) | known_points (eq. 3.9)
  k1: 1.0                    # S = k1 L + k2 R, per metre travelled [1/m]; chosen: S reads in metres of travel
  k2: 0.1275                 # per radian turned [1/rad]; chosen: mecanum wheels travel (l_x + l_y) = 0.055 + 0.0725 m per radian of body rotation, so S is wheel travel
  cell_entropy: shannon      # shannon: -p ln p - (1-p) ln(1-p) | thesis: -p ln p (eq. 3.5 literally); chosen: the entropy of a binary cell, largest for unknown (p = 0.5)
  entropy_alpha: 0.2         # alpha of eq. 3.8 [1/(nat m^2)]; chosen (not yet measured): mapping 8 m^2 new (ln2 * 8 = 5.5 nat m^2) at S = 2.5 gives r = 0.85, the scale of the -1/+1 heuristics
  entropy_beta: 0.5          # beta of eq. 3.8 [nat m^2 per unit S]; chosen (not yet measured): a metre must reveal >= 0.72 m^2 to pay; lower it against oscillation (4.4.3)
  known_points_gamma: 1.0    # gamma of eq. 3.9; chosen: the first scan's full disc
  lidar_range_m: 2.5         # R of eq. 3.9, effective detection range [m]; chosen: indoors walls bound the 10 m lidar; half the 4-5 m rooms of the thesis maps
  failure_reward: -1.0       # eq. 3.10-3.11 (thesis)
  completion_reward: 1.0     # eq. 3.12 (thesis)
  min_motion_m: 0.10         # less travel than this is "not moving" (eq. 3.11) [m]; chosen: under one robot length, the navigator's goal tolerance scale
  end_on_failure: true       # failures end the episode (thesis 4.3.1, figure 4.10)

episode:
  completion_ratio:          # done when rho > this (eq. 3.12), per world name; wins over the world YAML
    simple: 0.90             # thesis 4.4.1
    complex: 0.85            # thesis 4.4.3
  default_completion_ratio: 0.90  # worlds not listed use their YAML's explore.completion_ratio, else this (thesis 3.12)
  step_limit: 50             # decisions per episode, then truncation [steps]; a world's explore.step_limit > 0 wins; chosen: thesis gives none, ~3x what a good policy needs on complex

learner:                     # D3QN (table 3.4), PER (table 3.5)
  gamma: 0.90                # discount (table 3.4), per decision
  discount_length_m: 0.0     # > 0: gamma again per this many metres driven in a step, gamma^(1 + L / this) (semi-MDP; a step's value then falls with its length, not only with the count of steps); 0: per decision only, as the thesis [m]
  lr: 0.001                  # Adam learning rate (table 3.4; the optimiser is chosen: the thesis names none)
  epsilon_start: 0.5         # table 3.4
  epsilon_final: 0.05        # table 3.4, reached after num_training steps (eq. 3.13)
  num_training: 10000        # training steps (table 3.4): epsilon and beta anneal over this many stored transitions
  replay_size: 2000          # replay capacity [transitions] (table 3.4)
  update_steps: 100          # learn steps between target-network copies (table 3.4)
  batch_size: 32             # table 3.4
  learning_starts: 32        # transitions before the first learn step; chosen: table 3.1 learns from the start, this waits for one batch
  learn_every: 1             # K of table 3.1, env steps per learn step; chosen: one update per decision (decisions are slow)
  loss: mse                  # mse (eq. 3.15) | huber
  grad_clip_norm: 10.0       # max global gradient norm, 0 = off; chosen: as in the dueling-DQN paper (Wang et al. 2016)
  per_eps: 1.0e-4            # eps_PER (table 3.5)
  per_alpha: 0.6             # alpha_PER (table 3.5)
  per_beta_init: 0.4         # beta_init (table 3.5), to 1 over num_training (eq. 3.14)
