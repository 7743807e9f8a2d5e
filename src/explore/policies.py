"""Exploration policies that `evaluate` compares, on any backend (they read only the episode's
map and pose, as a robot would).

- `FrontierPolicy`: the thesis's "boundary-based algorithm" (Yamauchi 1997) as explore_lite
  implements it: frontier cells (free, next to unknown) clustered 8-connected; clusters shorter
  than min_frontier_size_m dropped; cost = potential_scale * distance - gain_scale * size, with
  the distance from the robot to the cluster's nearest cell and the size the cluster's length,
  both in metres (explore_lite multiplies both by the resolution once more; the ranking is the
  same up to scale); the goal is the cluster's valid cell (eq. 3.10: clear of obstacles) nearest
  its centroid (explore_lite sends the centroid itself, which can lie in unknown or occupied
  space on a curved frontier). A goal
  whose navigation fails, that does not move the robot, or whose step reveals almost nothing
  (a frontier the lidar cannot see past: explore_lite's "no progress" blacklisting) is
  blacklisted: any later goal within blacklist_radius_m of it is skipped. Finished when no
  frontier remains.
- `NearestFrontierPolicy`: the same with gain_scale 0 and no minimum size.
- `UtilityFrontierPolicy`: the same candidates and blacklist, ranked by a linear utility of
  each frontier's features (path length, size, the unknown area in view from its goal, ...)
  whose weights `policy_search` learns on the grid model.
- `RandomValidPolicy`: a uniform random action among the valid targets (eq. 3.10).
- `AgentPolicy`: a trained D3QN agent, greedy.

`goal(episode)` returns a map-frame goal (x, y, yaw) or None when the policy is finished;
`feedback(goal, info)` tells it how the decision went.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from explore.decision.actions import VALID, point_cells
from explore.decision.state import frontier_cells
from explore.exploration import Episode, path_lengths_m

Goal = tuple[float, float, float]


@dataclass
class FrontierOptions:
    """explore_lite's parameters (defaults as there)."""

    potential_scale: float = 3.0  # weight of the distance to the frontier [1/m]
    gain_scale: float = 1.0  # weight of the frontier's size [1/m]
    min_frontier_size_m: float = 0.75  # shorter frontiers are ignored [m]
    blacklist_radius_m: float = 0.5  # goals this close to a failed one are skipped [m]
    min_gain_nat_m2: float = 0.05  # a goal whose step revealed less is blacklisted [nat m^2]


@dataclass
class Frontier:
    size_m: float  # cells x resolution [m]
    distance_m: float  # robot to the nearest cell [m]
    goal_xy: tuple[float, float]  # the cell nearest the centroid [m]
    centroid_xy: tuple[float, float]


def find_frontiers(episode: Episode) -> list[Frontier]:
    """Frontier clusters of the episode's current map (8-connected components)."""
    m, pose = episode.obs.map, episode.obs.pose

    # Goals must be valid targets (clear of obstacles, eq. 3.10) like any other policy's.
    def valid(points: np.ndarray) -> np.ndarray:
        return (
            episode.actions.classify_points(
                points, m.grid, m.resolution_m, m.origin_xy_m, within_window=False
            )
            == VALID
        )

    # The whole map: the state window bounds only the action grid, not a baseline's goals.
    return frontier_clusters(
        m.grid, episode.cfg.grid.occupied_threshold, m.resolution_m, m.origin_xy_m, pose, valid
    )


def frontier_clusters(
    grid: np.ndarray,
    occupied_threshold: int,
    resolution_m: float,
    origin_xy_m,
    robot_xy_m,
    valid: Callable[[np.ndarray], np.ndarray],
) -> list[Frontier]:
    """Frontier clusters (8-connected) of an int8 grid; valid maps map-frame points [N, 2] to
    bool, and a cluster with no valid cell is dropped."""
    cells = frontier_cells(grid, occupied_threshold, resolution_m, origin_xy_m)
    labels, n = ndimage.label(cells, structure=np.ones((3, 3), bool))
    if n == 0:
        return []
    rows, cols = np.nonzero(labels)
    ids = labels[rows, cols]
    xs = origin_xy_m[0] + (cols + 0.5) * resolution_m
    ys = origin_xy_m[1] + (rows + 0.5) * resolution_m
    ok_all = valid(np.stack([xs, ys], 1))
    out = []
    for k in range(1, n + 1):
        sel = ids == k
        fx, fy = xs[sel], ys[sel]
        cx, cy = float(fx.mean()), float(fy.mean())
        ok = ok_all[sel]
        if not ok.any():
            continue
        i = int(np.argmin(np.where(ok, (fx - cx) ** 2 + (fy - cy) ** 2, np.inf)))
        d = float(np.min(np.hypot(fx - robot_xy_m[0], fy - robot_xy_m[1])))
        out.append(Frontier(sel.sum() * resolution_m, d, (float(fx[i]), float(fy[i])), (cx, cy)))
    return out


def _yaw_towards(pose, xy) -> float:
    dx, dy = xy[0] - pose[0], xy[1] - pose[1]
    return math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-9 else float(pose[2])


class FrontierPolicy:
    name = "frontier"

    def __init__(self, options: FrontierOptions | None = None) -> None:
        self.o = options or FrontierOptions()
        self.blacklist: list[tuple[float, float]] = []
        self.revealed = 0.0

    def reset(self) -> None:
        self.blacklist = []
        self.revealed = 0.0  # entropy reduction of the episode so far [nat m^2]

    def _blacklisted(self, xy: tuple[float, float]) -> bool:
        r = self.o.blacklist_radius_m
        return any(math.hypot(xy[0] - b[0], xy[1] - b[1]) < r for b in self.blacklist)

    def cost(self, f: Frontier) -> float:
        return self.o.potential_scale * f.distance_m - self.o.gain_scale * f.size_m

    def ranked(self, frontiers: list[Frontier]) -> list[Frontier]:
        """The frontiers it would drive to, best (lowest cost) first: long enough and not
        blacklisted."""
        keep = [
            f
            for f in frontiers
            if f.size_m >= self.o.min_frontier_size_m and not self._blacklisted(f.goal_xy)
        ]
        return sorted(keep, key=self.cost)

    def goal(self, episode: Episode) -> Goal | None:
        ranked = self.ranked(find_frontiers(episode))
        if not ranked:
            return None
        best = ranked[0]
        return (*best.goal_xy, _yaw_towards(episode.obs.pose, best.goal_xy))

    def feedback(self, goal: Goal, info: dict) -> None:
        gain = info["entropy_reduction"] - self.revealed
        self.revealed = info["entropy_reduction"]
        failed = info["nav"] != "succeeded" or info["outcome"] != "moved"
        if (failed and info["outcome"] != "completed") or gain < self.o.min_gain_nat_m2:
            self.blacklist.append(goal[:2])


def visible_unknown_m2(
    grid: np.ndarray,
    occupied_threshold: int,
    resolution_m: float,
    origin_xy_m,
    points_xy_m: np.ndarray,
    ranges_m: tuple[float, ...],
    num_rays: int = 120,
    wall_margin_m: float = 0.0,
) -> np.ndarray:
    """float [N, len(ranges_m)]: the unknown area a 360-degree scan from each point would see
    within each range if unknown space were empty [m^2]. Rays stop at the first occupied cell;
    beyond the grid is unknown. The area is the polar integral sum(r dr dtheta) over the unknown
    samples (every half cell), so it does not depend on the grid's resolution. Obstacles grow by
    wall_margin_m (whole cells, rounded down) first: a SLAM grid draws walls with gaps of a cell
    or two that rays would see through."""
    h, w = grid.shape
    margin = int(wall_margin_m / resolution_m + 1e-9)
    if margin > 0:
        walls = ndimage.maximum_filter(grid, size=2 * margin + 1, mode="constant", cval=-1)
        grid = np.where(walls >= occupied_threshold, walls, grid)
    dr = 0.5 * resolution_m
    r_m = np.arange(0.0, max(ranges_m), dr)
    angles = np.linspace(0.0, 2.0 * np.pi, num_rays, endpoint=False)
    dx, dy = np.cos(angles)[:, None] * r_m, np.sin(angles)[:, None] * r_m
    area = r_m * dr * (2.0 * np.pi / num_rays)  # [m^2] per sample
    out = np.zeros((len(points_xy_m), len(ranges_m)))
    for i, (x, y) in enumerate(points_xy_m):
        samples = np.stack([x + dx, y + dy], -1).reshape(-1, 2)
        rows, cols, inside = (
            a.reshape(dx.shape) for a in point_cells(samples, grid.shape, resolution_m, origin_xy_m)
        )
        v = np.where(inside, grid[np.clip(rows, 0, h - 1), np.clip(cols, 0, w - 1)], -1)
        blocked = v >= occupied_threshold
        first = np.where(blocked.any(1), blocked.argmax(1), len(r_m))
        seen = (np.arange(len(r_m))[None, :] < first[:, None]) & (v < 0)
        per_radius = (seen * area).sum(0)
        out[i] = [per_radius[r_m <= r].sum() for r in ranges_m]
    return out


@dataclass
class UtilityOptions(FrontierOptions):
    """A frontier policy that ranks by a linear utility of each frontier's features, its
    weights found by policy search (`rosrun explore policy_search`). The defaults are the
    frontier baseline's ranking (3 x distance - size, over 3)."""

    # Per feature of UTILITY_FEATURES, in its inverse unit; the lowest score wins.
    weights: tuple[float, ...] = (0.0, -1.0 / 3.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    view_range_m: float = 10.0  # view_m2's range: the lidar's [m]
    near_range_m: float = 4.0  # view_near_m2's range [m]
    # Walls grow by this before the views are cast (whole cells, rounded down: none on the grid
    # model's 0.2 m cells, two on a 0.05 m SLAM grid, whose walls have gaps rays see through) [m]
    view_wall_margin_m: float = 0.1
    neighbour_radius_m: float = 5.0  # neighbours' radius [m]
    isolation_cap_m: float = 30.0  # isolation_m when it is the only frontier [m]


UTILITY_FEATURES = (
    "path_m",  # path length to the goal through known free space [m]
    "size_m",  # the cluster's length [m]
    "view_m2",  # unknown area visible from the goal within view_range_m [m^2]
    "view_near_m2",  # the same within near_range_m [m^2]
    "distance_m",  # straight line to the cluster's nearest cell (the baseline's) [m]
    "isolation_m",  # straight line to the nearest other frontier's goal [m]
    "neighbours",  # other frontiers' goals within neighbour_radius_m
    "rank",  # position in the baseline's order (0 = its choice)
)


def utility_features(
    o: UtilityOptions,
    ranked: list[Frontier],
    grid: np.ndarray,
    occupied_threshold: int,
    resolution_m: float,
    origin_xy_m,
    lengths_m: np.ndarray,
) -> np.ndarray:
    """float [N, len(UTILITY_FEATURES)] for the baseline's ranked frontiers. A goal no path leads
    to gets the longest path of those that have one plus its straight-line distance (as the
    agents' acting_bias). lengths_m: path_lengths_m's grid [m]."""
    goals = np.array([f.goal_xy for f in ranked])
    rows, cols, _ = point_cells(goals, lengths_m.shape, resolution_m, origin_xy_m)
    path = lengths_m[rows, cols].astype(float)
    straight = np.array([f.distance_m for f in ranked])
    finite = np.isfinite(path)
    path = np.where(finite, path, (path[finite].max() if finite.any() else 0.0) + straight)
    views = visible_unknown_m2(
        grid,
        occupied_threshold,
        resolution_m,
        origin_xy_m,
        goals,
        (o.view_range_m, o.near_range_m),
        wall_margin_m=o.view_wall_margin_m,
    )
    between = np.hypot(*(goals[:, None, :] - goals[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(between, np.inf)
    isolation = np.minimum(between.min(1), o.isolation_cap_m)
    neighbours = (between < o.neighbour_radius_m).sum(1)
    sizes = np.array([f.size_m for f in ranked])
    rank = np.arange(len(ranked), dtype=float)
    return np.stack(
        [path, sizes, views[:, 0], views[:, 1], straight, isolation, neighbours, rank], 1
    )


class UtilityFrontierPolicy(FrontierPolicy):
    """The frontier baseline's candidates and blacklist, ranked by UtilityOptions.weights."""

    name = "utility"

    def __init__(self, options: UtilityOptions | None = None) -> None:
        super().__init__(options or UtilityOptions())

    def goal(self, episode: Episode) -> Goal | None:
        ranked = self.ranked(find_frontiers(episode))
        if not ranked:
            return None
        best = ranked[0]
        if len(ranked) > 1:
            m, threshold = episode.obs.map, episode.cfg.grid.occupied_threshold
            lengths = path_lengths_m(m, episode.obs.pose[:2], threshold)
            phi = utility_features(
                self.o, ranked, m.grid, threshold, m.resolution_m, m.origin_xy_m, lengths
            )
            best = ranked[int(np.argmin(phi @ np.asarray(self.o.weights)))]
        return (*best.goal_xy, _yaw_towards(episode.obs.pose, best.goal_xy))


def load_utility_policy(path) -> UtilityFrontierPolicy:
    """The utility policy of a policy_search model file."""
    try:
        options = json.loads(Path(path).read_text())["options"]
        options["weights"] = tuple(float(w) for w in options["weights"])
        if len(options["weights"]) != len(UTILITY_FEATURES):
            raise ValueError(
                f"{len(options['weights'])} weights for {len(UTILITY_FEATURES)} features"
            )
        return UtilityFrontierPolicy(UtilityOptions(**options))
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ValueError(f"utility model {path}: {e}") from e


class NearestFrontierPolicy(FrontierPolicy):
    name = "nearest"

    def __init__(self) -> None:
        super().__init__(
            FrontierOptions(potential_scale=1.0, gain_scale=0.0, min_frontier_size_m=0)
        )


class RandomValidPolicy:
    name = "random"

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        pass

    def goal(self, episode: Episode) -> Goal | None:
        valid = np.flatnonzero(episode.valid_mask())
        if len(valid) == 0:
            return None
        return episode.actions.goal(int(self.rng.choice(valid)), episode.obs.pose)

    def feedback(self, goal: Goal, info: dict) -> None:
        pass


class AgentPolicy:
    """A trained agent, greedy (masking invalid actions only if its own config says so: a
    model trained with masks never learnt the value of the others; spent goals always, or a
    greedy policy on a state that does not change picks them forever)."""

    name = "d3qn"

    def __init__(self, agent) -> None:
        self.agent = agent

    def reset(self) -> None:
        pass

    def goal(self, episode: Episode) -> Goal | None:
        mask = episode.acting_mask(self.agent.cfg.actions.mask_invalid)
        bias = episode.acting_bias(self.agent.cfg.actions.distance_cost_per_m)
        action = self.agent.act(episode.state(), mask, greedy=True, bias=bias)
        return episode.actions.goal(action, episode.obs.pose)

    def feedback(self, goal: Goal, info: dict) -> None:
        pass


BASELINES = {
    "frontier": FrontierPolicy,
    "nearest": NearestFrontierPolicy,
    "random": RandomValidPolicy,
}


def make_baseline(name: str, seed: int = 0):
    """A baseline policy by name (frontier, nearest, random)."""
    if name not in BASELINES:
        raise ValueError(f"unknown baseline '{name}' ({', '.join(BASELINES)})")
    return RandomValidPolicy(seed) if name == "random" else BASELINES[name]()
