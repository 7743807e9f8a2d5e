"""The decision module (thesis 3.3): state encoding, action space, rewards and the D3QN-PER
learner, free of ROS so the ROS node and the in-process environment share one implementation.

    from explore.decision import (AgentConfig, load_agent_config, Window, encode_state,
                                  ActionSpace, step_reward, D3QNAgent, save_checkpoint,
                                  load_checkpoint)

    cfg = load_agent_config()                               # config/agent.yaml, strict keys
    window = Window.for_map(cfg, map_origin_xy, map_size_xy)  # what the network sees
    actions = ActionSpace(cfg, window)                       # actions.n goal points
    agent = D3QNAgent(cfg, actions.n, state_shape(cfg), seed)

    s = encode_state(grid, resolution, origin_xy, pose, history, cfg, window)  # uint8 [C, H, W]
    mask = actions.valid_mask(grid, resolution, origin_xy) if cfg.actions.mask_invalid else None
    a = agent.act(s, mask)                                   # greedy=True for evaluation
    x, y, yaw = actions.goal(a, pose)                        # eq. 3.16, 3.17
    target = TARGET_NAMES[actions.classify(grid, resolution, origin_xy)[a]]
    ... navigate (unless target is invalid), then:
    res = step_reward(cfg, grid, new_grid, resolution, target=target, nav="succeeded",
                      length_m=L, rotation_rad=R, rho=rho, completion_ratio=completion_ratio(
                      cfg, world), step=t, step_limit=step_limit(cfg))
    agent.store(s, a, res.reward, s2, res.terminated, res.truncated, res.length_m)
    stats = agent.learn()                                    # None until learning starts
    save_checkpoint(run_dir / "checkpoint.pt", agent); load_checkpoint(path, agent)

Grids are int8 [H, W] with row 0 at the minimum y (-1 unknown, 0 free, 1..100 occupied),
poses (x, y, yaw) in the map frame in metres and radians.
"""

from explore.decision.actions import OBSTACLE, TARGET_NAMES, UNKNOWN, VALID, ActionSpace
from explore.decision.agent import D3QNAgent, double_dqn_target, linear_schedule
from explore.decision.checkpoint import (
    CheckpointError,
    checkpoint_overrides,
    differences,
    load_checkpoint,
    save_checkpoint,
    save_policy,
)
from explore.decision.config import (
    AgentConfig,
    completion_ratio,
    load_agent_config,
    step_limit,
)
from explore.decision.rewards import (
    Outcome,
    StepResult,
    efficiency,
    entropy_reduction,
    exploration_rate,
    map_entropy,
    path_cost,
    step_reward,
)
from explore.decision.state import Window, encode_state, state_shape

__all__ = [
    "OBSTACLE",
    "TARGET_NAMES",
    "UNKNOWN",
    "VALID",
    "ActionSpace",
    "AgentConfig",
    "CheckpointError",
    "D3QNAgent",
    "Outcome",
    "StepResult",
    "Window",
    "completion_ratio",
    "double_dqn_target",
    "efficiency",
    "encode_state",
    "entropy_reduction",
    "exploration_rate",
    "linear_schedule",
    "load_agent_config",
    "load_checkpoint",
    "map_entropy",
    "path_cost",
    "save_checkpoint",
    "save_policy",
    "checkpoint_overrides",
    "differences",
    "state_shape",
    "step_limit",
    "step_reward",
]
