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
- `RandomValidPolicy`: a uniform random action among the valid targets (eq. 3.10).
- `AgentPolicy`: a trained D3QN agent, greedy.

`goal(episode)` returns a map-frame goal (x, y, yaw) or None when the policy is finished;
`feedback(goal, info)` tells it how the decision went.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from explore.decision.actions import VALID
from explore.decision.state import frontier_cells
from explore.exploration import Episode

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
