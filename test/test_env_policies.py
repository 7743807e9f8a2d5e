"""The gymnasium API of the in-process backend on the real core, and the baseline policies on
hand-built maps with exact values."""

import math

import numpy as np
import pytest

from explore.decision import AgentConfig
from explore.env import ExploreEnv
from explore.exploration import Episode, MapView, NavResult, Observation, path_lengths_m
from explore.policies import FrontierPolicy, NearestFrontierPolicy, find_frontiers


def test_gym_api_on_the_core_backend_is_deterministic_for_a_seed() -> None:
    def play(seed: int) -> list[tuple]:
        env = ExploreEnv("simple", seed=seed)
        obs, info = env.reset()
        assert env.observation_space.contains(obs)
        assert 0.3 < info["rho"] < 1.0
        ep = env.episode
        out = []
        for x, y in [(1.4, 0.2), (3.0, 1.0)]:
            obs, reward, terminated, truncated, info = env.step(ep.actions.index(x, y))
            assert env.observation_space.contains(obs)
            for key in ("rho", "path_cost", "efficiency", "path_length_m", "outcome"):
                assert key in info
            out.append((reward, terminated, truncated, info["rho"], info["path_length_m"]))
            if terminated or truncated:
                break
        return out

    a, b = play(3), play(3)
    assert a == b
    assert a[0][4] > 0.5  # the first goal is 1.4 m away and was driven to


def test_the_core_backend_ends_a_goal_a_map_shows_explored() -> None:
    from explore import config
    from explore.env import CoreBackend

    goals = [(2.6, 0.6, 0.0), (4.2, 1.4, 0.0)]  # valid on `complex`, beyond its first map's view

    def drive(radius_m: float) -> list:
        options = config.load_env_options()
        options.nav.explored_goal_radius_m = radius_m
        backend = CoreBackend("complex", seed=0, options=options)
        backend.reset()
        return [backend.navigate(goal)[0] for goal in goals]

    full, early = drive(0.0), drive(0.4)
    assert [n.status for n in full + early] == ["succeeded"] * 4
    assert all(n.reason.startswith("goal reached") for n in full)
    assert [n.reason for n in early] == ["target explored"] * 2
    # The first goal ends on a map after about a metre and a half of its 2.8 m trip.
    assert early[0].length_m < 0.6 * full[0].length_m
    assert sum(n.length_m for n in early) < sum(n.length_m for n in full)


def test_nav_settings_override_nav_yaml_by_dotted_key() -> None:
    from explore import config

    o = config.load_env_options(
        nav_settings=[("explored_goal_radius_m", 0.4), ("astar.cost_factor", 2)]
    )
    assert (o.nav.explored_goal_radius_m, o.nav.astar.cost_factor) == (0.4, 2.0)
    assert config.load_env_options().nav.explored_goal_radius_m == 0.0  # nav.yaml's
    with pytest.raises(ValueError, match="--nav_set astar.no_such_key"):
        config.load_env_options(nav_settings=[("astar.no_such_key", 1)])


class MapOnly:
    """A backend that only serves a fixed map (policies read nothing else)."""

    world_name = "hand"

    def __init__(self, grid: np.ndarray) -> None:
        self.grid = grid

    def reset(self) -> Observation:
        return Observation(MapView(self.grid, 0.1, (0.0, 0.0)), (0.5, 0.5, 0.0))

    def truth_free_area_m2(self):
        return None

    def completion_ratio(self):
        return None

    def step_limit(self):
        return None


def hand_map() -> np.ndarray:
    """3 x 2 m, all known except two unknown strips: a 1.0 m one along the top of the left
    half and a 0.5 m one along the top of the far right."""
    g = np.zeros((20, 30), np.int8)
    g[0, :] = g[:, 0] = g[:, -1] = 100
    g[-1, :] = 100
    g[-1, 2:12] = -1  # 10 unknown cells on the top row: frontier below them, 1.0 m
    g[-1, 24:29] = -1  # 5 cells: 0.5 m, under min_frontier_size_m
    return g


def small_cfg() -> AgentConfig:
    cfg = AgentConfig()
    cfg.state.window_size_m = (3.2, 3.2)
    cfg.state.input_size_px = 16
    return cfg


def test_frontiers_are_clustered_and_sized_in_metres() -> None:
    ep = Episode(small_cfg(), MapOnly(hand_map()))
    ep.start()
    fronts = sorted(find_frontiers(ep), key=lambda f: f.size_m)
    # Walls close the map's edge except at the two strips: one cluster each. The 0.5 m one
    # lies outside the 3.2 m state window, which bounds only the action grid.
    assert [round(f.size_m, 6) for f in fronts] == [0.5, 1.0]
    big = fronts[1]
    assert big.goal_xy[1] == pytest.approx(1.85)  # the free row under the unknown strip
    assert big.distance_m == pytest.approx(math.hypot(0.05, 1.85 - 0.5))  # cell x 0.45 m


def test_frontier_policy_cost_blacklist_and_done() -> None:
    ep = Episode(small_cfg(), MapOnly(hand_map()))
    ep.start()
    policy = FrontierPolicy()
    goal = policy.goal(ep)
    assert goal is not None and goal[1] == pytest.approx(1.85)  # the 0.5 m one is too small
    assert goal[0] < 1.3
    policy.feedback(goal, {"nav": "failed", "outcome": "nav_failed", "entropy_reduction": 0.0})
    assert policy.goal(ep) is None  # blacklisted, nothing else is big enough
    assert NearestFrontierPolicy().goal(ep) is not None  # no minimum size


class StandStill(MapOnly):
    """MapOnly whose every goal is reached at once and reveals nothing."""

    def navigate(self, goal):
        return NavResult("succeeded", "", 0.5, 0.0, 1.0), self.reset()


@pytest.mark.parametrize("gain", [0.0, 0.1])
def test_a_goal_reached_without_gain_is_spent(gain: float) -> None:
    cfg = small_cfg()
    cfg.actions.spent_gain_nat_m2 = gain
    ep = Episode(cfg, StandStill(hand_map()))
    ep.start()
    valid = ep.valid_mask()
    a = int(np.flatnonzero(valid)[0])
    _, _, info = ep.step(a)
    assert info["entropy_reduction"] == 0.0
    after = ep.valid_mask()
    assert after[a] == (gain == 0.0)  # spent only when the rule is on
    others = np.arange(len(valid)) != a
    assert np.array_equal(after[others], valid[others])
    ep.start()
    assert ep.valid_mask()[a]  # a new episode forgets


class Teleport(StandStill):
    """StandStill whose robot is at the goal after each one."""

    def navigate(self, goal):
        nav, obs = super().navigate(goal)
        return nav, Observation(obs.map, (goal[0], goal[1], 0.0))


def test_a_window_that_follows_the_robot_keeps_the_action_points_and_what_is_spent() -> None:
    cfg = small_cfg()
    cfg.state.window_follows_robot = True
    cfg.actions.spent_gain_nat_m2 = 0.1
    ep = Episode(cfg, Teleport(hand_map()))
    ep.start()
    assert ep.window.origin_xy_m == pytest.approx((0.5 - 1.6, 0.5 - 1.6))
    points = {tuple(np.round(p, 6)) for p in ep.actions.points}
    a = ep.actions.index(1.5, 1.3)
    x, y, _ = ep.actions.goal(a, ep.obs.pose)
    ep.step(a)  # reached, no gain: spent
    # The robot is at the cell centre (1.5, 1.5), 2.5 spacings from the start on each axis:
    # the window moved 3 whole 0.4 m spacings (half up) towards it.
    assert (x, y) == pytest.approx((1.5, 1.5))
    assert ep.window.origin_xy_m == pytest.approx((-1.1 + 1.2, -1.1 + 1.2))
    moved = {tuple(np.round(p, 6)) for p in ep.actions.points}
    assert len(points & moved) == 5 * 5  # two 8 x 8 grids three spacings apart
    assert ep.spent[ep.actions.index(x, y)]  # still spent, at its new index
    assert ep.spent.sum() == 1


def test_frontier_targets_only_narrows_the_valid_targets_and_falls_back_to_all() -> None:
    cfg = small_cfg()
    ep = Episode(cfg, StandStill(hand_map()))
    ep.start()
    valid = ep.valid_mask()
    cfg.actions.frontier_targets_only = True
    m = ep.obs.map
    near = ep.actions.frontier_mask(m.grid, m.resolution_m, m.origin_xy_m)
    assert (valid & near).any() and (valid & ~near).any()  # the map has both kinds
    assert np.array_equal(ep.valid_mask(), valid & near)
    ep.spent[valid & near] = True  # every frontier target spent: all other valid ones remain
    assert np.array_equal(ep.valid_mask(), valid & ~near)


def test_frontier_targets_narrowed_to_long_frontiers_and_known_cells() -> None:
    cfg = small_cfg()
    cfg.actions.frontier_targets_only = True
    g = hand_map()
    g[-2, 2:12] = -1  # the 1.0 m strip two cells deep, so action points lie in it
    ep = Episode(cfg, StandStill(g))
    ep.start()
    pts = ep.actions.points

    def targets() -> set[tuple[float, float]]:
        return {tuple(np.round(pts[i], 6)) for i in np.flatnonzero(ep.valid_mask())}

    # Under the strip (x 0.2-1.2 m): the free points 0.3 m below its frontier, and the
    # unknown points in it that eq. 3.10's radius makes valid (not the one 0.14 m from the
    # wall at its end).
    xs = (0.3, 0.7, 1.1)
    assert targets() == {(x, 1.5) for x in xs} | {(0.3, 1.9), (0.7, 1.9)}
    cfg.actions.frontier_targets_known = True
    assert targets() == {(x, 1.5) for x in xs}
    # The strip's frontier: 12 cells of 0.1 m (under it and beside its two ends).
    cfg.actions.frontier_min_size_m = 1.2
    assert targets() == {(x, 1.5) for x in xs}
    # Too short: no long frontier, so the targets near any frontier (the hall whose opening
    # the map draws in pieces)...
    cfg.actions.frontier_min_size_m = 1.25
    m = ep.obs.map
    assert not ep.actions.frontier_mask(m.grid, 0.1, m.origin_xy_m).any()
    assert targets() == {(x, 1.5) for x in xs}
    # ... and with those spent, every valid one.
    ep.spent[ep.valid_mask()] = True
    assert np.array_equal(
        ep.valid_mask(), ep.actions.valid_mask(m.grid, 0.1, m.origin_xy_m) & ~ep.spent
    )
    assert ep.valid_mask().any()


def test_path_lengths_run_through_known_free_space_around_walls() -> None:
    # 3 x 2 m, walled; an inner wall at x 1.5 m from the bottom up to y 1.4 m; the top right
    # unknown.
    g = np.zeros((20, 30), np.int8)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = 100
    g[:14, 15] = 100
    g[10:, 25:29] = -1
    view = MapView(g, 0.1, (0.0, 0.0))
    d = path_lengths_m(view, (0.55, 0.55), occupied_threshold=50)
    assert d[5, 5] == 0.0
    assert d[5, 9] == pytest.approx(0.4, abs=1e-6)  # 4 cells straight along x
    assert d[9, 9] == pytest.approx(0.4 * math.sqrt(2), abs=1e-6)  # 4 diagonal steps
    # Beyond the inner wall: around its top end, at least the straight lines through the
    # wall's corner (1.55, 1.45) m, 2.38 m, where straight across is 1.5 m.
    corner = math.hypot(1.55 - 0.55, 1.45 - 0.55) + math.hypot(2.05 - 1.55, 1.45 - 0.55)
    assert corner < d[5, 20] < corner + 0.5
    assert np.isinf(d[15, 27])  # unknown
    assert np.isinf(d[5, 15])  # the wall


def test_acting_bias_charges_the_path_length_and_ranks_unreachable_targets_last() -> None:
    cfg = small_cfg()
    ep = Episode(cfg, StandStill(hand_map()))
    ep.start()
    assert ep.acting_bias(0.0) is None  # off
    d = ep.target_distances_m()
    bias = ep.acting_bias(0.5)
    reachable = np.isfinite(d)
    assert reachable.any() and (~reachable).any()  # walls, unknown and the padding
    assert np.allclose(bias[reachable], -0.5 * d[reachable])
    assert bias[~reachable].max() < bias[reachable].min()
    # A point on the robot's row of cells (0.5 m is cell 5; 0.3 m, by floating point, cell 2).
    i = ep.actions.index(1.1, 0.3)
    x, y = ep.actions.points[i]
    dx, dy = math.floor(x / 0.1) - 5, math.floor(y / 0.1) - 5
    octile = max(abs(dx), abs(dy)) + (math.sqrt(2) - 1) * min(abs(dx), abs(dy))
    assert d[i] == pytest.approx(0.1 * octile, abs=1e-6)


class Fails(MapOnly):
    """MapOnly whose every goal is aborted where the robot stands."""

    def navigate(self, goal):
        return NavResult("failed", "no_path", 0.0, 0.0, 1.0), self.reset()


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_a_failed_goal_spends_the_action_points_around_it(radius: float) -> None:
    cfg = small_cfg()
    cfg.actions.failed_goal_radius_m = radius
    ep = Episode(cfg, Fails(hand_map()))
    ep.start()
    valid = ep.valid_mask()
    a = ep.actions.index(1.1, 1.1)
    assert valid[a]
    ep.step(a)
    pts = ep.actions.points
    around = (np.hypot(pts[:, 0] - 1.1, pts[:, 1] - 1.1) <= radius) & (radius > 0)
    # 0.5 m: the point and its 4 straight neighbours 0.4 m away (diagonals are 0.57 m).
    assert around.sum() == (5 if radius else 0)
    assert np.array_equal(ep.valid_mask(), valid & ~around)
