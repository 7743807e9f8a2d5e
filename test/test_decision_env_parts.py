"""Config, state encoding, action space and rewards on hand-built maps, with exact values."""

import math
from pathlib import Path

import numpy as np
import pytest

from explore.decision import (
    OBSTACLE,
    UNKNOWN,
    VALID,
    ActionSpace,
    AgentConfig,
    Outcome,
    Window,
    completion_ratio,
    efficiency,
    encode_state,
    entropy_reduction,
    exploration_rate,
    load_agent_config,
    map_entropy,
    step_limit,
    step_reward,
)
from explore.decision.config import AGENT_YAML
from explore.decision.rewards import known_points_reward, path_cost

LN2 = math.log(2.0)


def cfg_3m2() -> AgentConfig:
    """A 3.2 m window at 16 px (0.2 m/px) and actions every 0.4 m (8 x 8 = 64)."""
    cfg = AgentConfig()
    cfg.state.window_size_m = (3.2, 3.2)
    cfg.state.input_size_px = 16
    return cfg


def half_known_grid(wall_col: int) -> np.ndarray:
    """2 x 2 m at 0.1 m: x < 1.2 m free, beyond unknown, a wall at column wall_col."""
    grid = np.full((20, 20), -1, np.int8)
    grid[:, :12] = 0
    grid[:, wall_col] = 100
    return grid


# -- config ---------------------------------------------------------------------------------


def test_shipped_yaml_equals_the_documented_defaults():
    assert load_agent_config() == AgentConfig()


def test_an_unknown_key_is_an_error_naming_the_file_and_key(tmp_path: Path):
    bad = tmp_path / "agent.yaml"
    bad.write_text("learner:\n  gama: 0.9\n")
    with pytest.raises(ValueError, match=rf"{bad}.learner: unknown key 'gama'"):
        load_agent_config(bad)
    bad.write_text("learner:\n  batch_size: 3.5\n")
    with pytest.raises(ValueError, match="learner.batch_size: expected an integer"):
        load_agent_config(bad)


def test_overrides_and_per_world_thresholds():
    cfg = load_agent_config(AGENT_YAML, **{"reward.kind": "known_points", "learner.gamma": 0.5})
    assert (cfg.reward.kind, cfg.learner.gamma) == ("known_points", 0.5)
    assert completion_ratio(cfg, "simple", 0.95) == 0.90  # agent.yaml wins for listed worlds
    assert completion_ratio(cfg, "complex") == 0.85
    assert completion_ratio(cfg, "office", 0.95) == 0.95  # else the world's own value
    assert completion_ratio(cfg, "office") == 0.90
    assert (step_limit(cfg, 0), step_limit(cfg, 12)) == (50, 12)


# -- state ----------------------------------------------------------------------------------


def test_state_channels_on_a_hand_built_map_with_obstacle_padding():
    cfg = cfg_3m2()
    grid = half_known_grid(wall_col=4)  # wall x in [0.4, 0.5): pixel column 2
    s = encode_state(grid, 0.1, (0.0, 0.0), (0.3, 1.1, 0.0), [], cfg)
    assert s.shape == (3, 16, 16) and s.dtype == np.uint8
    occ, frontier, pose = s
    expected_row = [0, 0, 255, 0, 0, 0, 128, 128, 128, 128] + [255] * 6  # free|wall|unknown|pad
    for r in range(10):
        assert occ[r].tolist() == expected_row
    assert (occ[10:] == 255).all()  # beyond the 2 m map: padding as obstacle (4.4.4)
    # Frontier: free x in [1.1, 1.2) next to the unknown (pixel column 5), and the free cells on
    # the map edge are not frontier: beyond them is padding, not unknown.
    expected = np.zeros((16, 16), np.uint8)
    expected[:10, 5] = 255
    np.testing.assert_array_equal(frontier, expected)
    # Pose: disc of 0.2 m around (0.3, 1.1), the centre of pixel (row 5, col 1).
    assert sorted(zip(*np.nonzero(pose), strict=True)) == [(4, 1), (5, 0), (5, 1), (5, 2), (6, 1)]
    assert set(np.unique(pose)) == {0, 255}


def test_history_channel_and_a_window_larger_than_the_grid_reads_unknown():
    cfg = cfg_3m2()
    cfg.state.history_channel = True
    cfg.state.history_length = 1
    grid = np.zeros((10, 10), np.int8)  # 1 x 1 m free at the window's corner
    window = Window.for_map(cfg, (0.0, 0.0), (2.0, 2.0))  # the map area is 2 x 2 m
    s = encode_state(grid, 0.1, (0.0, 0.0), (0.5, 0.5, 0), [(0.1, 0.1), (0.9, 0.1)], cfg, window)
    assert s.shape == (4, 16, 16)
    assert (s[0, :5, :5] == 0).all() and (s[0, 5:10, :10] == 128).all()  # area, no grid yet
    assert (s[0, 10:] == 255).all() and (s[0, :, 10:] == 255).all()  # padding
    assert s[3, 0, 4] == 255 and s[3, 0, 0] == 0  # only the last position is drawn


# -- actions --------------------------------------------------------------------------------


def test_action_count_is_eq_3_3_and_index_goal_round_trips():
    cfg = cfg_3m2()
    actions = ActionSpace.for_grid(cfg, (20, 20), 0.1, (-1.0, 2.0))
    assert (actions.nx, actions.ny, actions.n) == (8, 8, 64)  # 3.2 * 3.2 / 0.4^2
    for a in range(actions.n):
        x, y, _ = actions.goal(a, (0.0, 0.0, 0.0))
        assert actions.index(x, y) == a
    assert actions.goal(9, (0, 0, 0))[:2] == pytest.approx((-1.0 + 0.6, 2.0 + 0.6))  # (1, 1)


def test_goal_yaw_is_atan2_from_robot_to_target_in_every_quadrant():
    actions = ActionSpace.for_grid(cfg_3m2(), (20, 20), 0.1, (0.0, 0.0))
    robot = (1.0, 1.0, 0.5)
    assert actions.goal(32, robot) == pytest.approx((0.2, 1.8, 3 * math.pi / 4))  # ix 0, iy 4
    assert actions.goal(0, robot)[2] == pytest.approx(-3 * math.pi / 4)  # (0.2, 0.2)
    assert actions.goal(4, robot)[2] == pytest.approx(-math.pi / 4)  # (1.8, 0.2)
    assert actions.goal(actions.index(1.0, 1.0), (1.0, 1.0, 0.5))[2] == 0.5  # there: keep yaw


def test_target_validity_unknown_obstacle_padding_and_the_frontier_radius():
    cfg = cfg_3m2()
    grid = half_known_grid(wall_col=6)  # wall x in [0.6, 0.7)
    actions = ActionSpace.for_grid(cfg, grid.shape, 0.1, (0.0, 0.0))
    row = actions.classify(grid, 0.1, (0.0, 0.0)).reshape(8, 8)[2]  # y = 1.0
    # x = 0.2 free, 0.6 wall, 1.0 free, 1.4 unknown 0.3 m from the frontier (radius 0.4),
    # 1.8 unknown 0.7 m away, 2.2.. padding.
    assert row.tolist() == [VALID, OBSTACLE, VALID, VALID, UNKNOWN, OBSTACLE, OBSTACLE, OBSTACLE]
    cfg.actions.frontier_radius_m = 0.0  # the thesis 3.3 rule
    assert actions.classify(grid, 0.1, (0.0, 0.0)).reshape(8, 8)[2, 3] == UNKNOWN
    cfg.actions.obstacle_clearance_m = 0.45  # now 0.2 and 1.0 are too close to the wall
    assert actions.valid_mask(grid, 0.1, (0.0, 0.0)).reshape(8, 8)[2, :3].tolist() == [False] * 3


def test_frontier_mask_keeps_targets_within_the_frontier_radius():
    cfg = cfg_3m2()
    grid = half_known_grid(wall_col=6)
    actions = ActionSpace.for_grid(cfg, grid.shape, 0.1, (0.0, 0.0))
    row = actions.frontier_mask(grid, 0.1, (0.0, 0.0)).reshape(8, 8)[2]  # y = 1.0
    # Frontier cells at x in [1.1, 1.2): 1.0 and 1.4 lie within 0.4 m of one, 0.2, 0.6 and 1.8
    # do not; padding (2.2..) has no map cell.
    assert row.tolist() == [False, False, True, True, False, False, False, False]
    known = np.zeros_like(grid)
    assert not actions.frontier_mask(known, 0.1, (0.0, 0.0)).any()  # no frontier at all


# -- rewards --------------------------------------------------------------------------------


def test_map_entropy_on_a_hand_built_map():
    grid = np.array([[-1, 0], [100, 50]], np.int8)  # p = 0.5, 0, 1, 0.5; cells 0.25 m^2
    assert map_entropy(grid, 0.5) == pytest.approx(2 * LN2 * 0.25)
    assert map_entropy(grid, 0.5, "thesis") == pytest.approx(2 * 0.5 * LN2 * 0.25)
    p = 0.2
    one = np.array([[20]], np.int8)
    assert map_entropy(one, 1.0) == pytest.approx(-p * math.log(p) - (1 - p) * math.log(1 - p))


def test_entropy_reduction_equals_the_entropy_drop_and_ignores_grid_growth():
    before = np.full((2, 2), -1, np.int8)
    after = np.array([[-1, 0], [100, 50]], np.int8)
    drop = map_entropy(before, 0.5) - map_entropy(after, 0.5)
    assert entropy_reduction(before, after, 0.5) == pytest.approx(drop) == pytest.approx(0.5 * LN2)
    grown = np.full((3, 4), -1, np.int8)  # the SLAM grid grew by unknown cells
    grown[:2, :2] = after
    assert entropy_reduction(before, grown, 0.5) == pytest.approx(0.5 * LN2)


def test_both_rewards_and_the_path_cost():
    cfg = AgentConfig()
    s = path_cost(cfg, 2.0, -math.pi)
    assert s == pytest.approx(2.0 + 0.1275 * math.pi)
    before = np.full((2, 2), -1, np.int8)
    after = np.array([[-1, 0], [100, 50]], np.int8)
    common = dict(
        target="valid",
        nav="succeeded",
        length_m=2.0,
        rotation_rad=math.pi,
        rho=0.5,
        completion_ratio=0.9,
        step=0,
        step_limit=50,
    )
    res = step_reward(cfg, before, after, 0.5, **common)
    assert res.outcome is Outcome.MOVED and not (res.terminated or res.truncated)
    assert res.reward == pytest.approx(0.2 * (0.5 * LN2 - 0.5 * s))
    cfg.reward.kind = "known_points"
    res = step_reward(cfg, before, after, 0.5, **common)
    assert res.known_gain == 3
    expected = 3 * 0.25 / (math.pi * 2.5**2 + 2 * math.pi * 2.5 * s)
    assert (
        res.reward == pytest.approx(expected) == pytest.approx(known_points_reward(cfg, 3, 0.5, s))
    )


@pytest.mark.parametrize(
    "target, nav, length, rho, outcome, reward, terminated",
    [
        ("unknown", "succeeded", 0.0, 0.95, Outcome.TARGET_UNKNOWN, -1.0, True),
        ("obstacle", "succeeded", 0.0, 0.5, Outcome.TARGET_OBSTACLE, -1.0, True),
        ("valid", "failed", 1.0, 0.95, Outcome.COMPLETED, 1.0, True),  # finished anyway
        ("valid", "failed", 1.0, 0.5, Outcome.NAV_FAILED, -1.0, True),
        ("valid", "collision", 1.0, 0.5, Outcome.COLLISION, -1.0, True),
        ("valid", "succeeded", 0.05, 0.5, Outcome.NOT_MOVING, -1.0, True),
        ("valid", "succeeded", 1.0, 0.91, Outcome.COMPLETED, 1.0, True),
        ("valid", "succeeded", 1.0, None, Outcome.MOVED, None, False),  # no ground truth
    ],
)
def test_heuristics_and_their_order(target, nav, length, rho, outcome, reward, terminated):
    grid = np.zeros((2, 2), np.int8)
    res = step_reward(
        AgentConfig(),
        grid,
        grid,
        0.5,
        target=target,
        nav=nav,
        length_m=length,
        rotation_rad=0.0,
        rho=rho,
        completion_ratio=0.9,
        step=3,
        step_limit=50,
    )
    assert (res.outcome, res.terminated, res.truncated) == (outcome, terminated, False)
    if reward is not None:
        assert res.reward == reward


def test_step_limit_truncates_and_does_not_terminate():
    grid = np.zeros((2, 2), np.int8)
    kw = dict(
        target="valid",
        nav="succeeded",
        length_m=1.0,
        rotation_rad=0.0,
        rho=0.5,
        completion_ratio=0.9,
        step_limit=5,
    )
    assert not step_reward(AgentConfig(), grid, grid, 0.5, step=3, **kw).truncated
    res = step_reward(AgentConfig(), grid, grid, 0.5, step=4, **kw)
    assert res.truncated and not res.terminated
    kw["nav"] = "collision"  # a failure on the last step terminates instead
    res = step_reward(AgentConfig(), grid, grid, 0.5, step=4, **kw)
    assert res.terminated and not res.truncated


def test_exploration_rate_and_efficiency():
    grid = np.array([[0, 0, -1], [100, 0, 10]], np.int8)  # 4 free cells of 0.25 m^2
    assert exploration_rate(grid, 0.5, 2.0, 50) == pytest.approx(0.5)
    assert exploration_rate(grid, 0.5, 0.5, 50) == 1.0  # SLAM overshoot is capped
    assert efficiency(6.0, 3.0) == 2.0 and efficiency(6.0, 0.0) == 0.0
