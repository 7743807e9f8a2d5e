"""One exploration episode, the same for every backend (thesis figure 4.10).

A backend moves a robot and maps: the ROS graph (`explore.nodes.decision.RosBackend`: simulator
or robot, SLAM and move_base) or the in-process core (`explore.env`). `Episode` turns what it
reports into states, rewards and the metrics of thesis 4.3.2 with the code of
`explore.decision`, so the learner never knows which backend it drives.

    ep = Episode(cfg, backend)
    s = ep.start()                      # backend.reset(); uint8 state [C, n, n]
    s2, result, info = ep.step(action)  # goal by eq. 3.16-3.17, navigate, reward eq. 3.8-3.12

Frames: everything is in the SLAM's map frame, whose origin is the robot's pose when the
episode began (the map starts where the robot does). The state window and the action grid are
centred there and fixed for the episode (`Window.centered`), the same in training and on a real
robot, where the extent of the building is unknown. Metrics: L and R are the distance driven
and the angle turned by odometry, S = k1 L + k2 R, rho = known free area / the ground-truth
free area reachable from the start (None without ground truth), eta = entropy reduction / S.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from scipy import ndimage

from explore.decision import (
    TARGET_NAMES,
    ActionSpace,
    AgentConfig,
    StepResult,
    Window,
    completion_ratio,
    encode_state,
    exploration_rate,
    step_limit,
    step_reward,
)
from explore.decision.rewards import Outcome


@dataclass
class MapView:
    """An occupancy grid: int8 [H, W], row 0 at the minimum y, -1 unknown, 0..100 occupied."""

    grid: np.ndarray
    resolution_m: float
    origin_xy_m: tuple[float, float]  # map-frame position of cell (0, 0)'s outer corner [m]


@dataclass
class Observation:
    map: MapView
    pose: tuple[float, float, float]  # robot (x, y, yaw) in the map frame [m, m, rad]
    sim_time_s: float = 0.0  # backend clock (sim time; wall time on a robot) [s]


@dataclass
class NavResult:
    """How one goal went. status: "succeeded", "failed" (aborted, timed out) or "collision"."""

    status: str
    reason: str = ""
    length_m: float = 0.0  # distance driven by odometry [m]
    rotation_rad: float = 0.0  # total absolute angle turned by odometry [rad]
    duration_s: float = 0.0  # backend time the goal took [s]
    trajectory: list[tuple[float, float]] = field(default_factory=list)  # map frame [m]


class Backend(Protocol):
    """What an episode needs from a robot, real or simulated."""

    world_name: str  # selects the completion ratio of agent.yaml

    def reset(self) -> Observation:
        """Start a new episode: robot at a start pose at rest, an empty SLAM map."""

    def navigate(self, goal: tuple[float, float, float]) -> tuple[NavResult, Observation]:
        """Drive to goal (map frame) through the planner; the result and the map after it."""

    def truth_free_area_m2(self) -> float | None:
        """Ground-truth free area reachable from this episode's start [m^2]; None on a robot."""

    def completion_ratio(self) -> float | None:
        """The world's own rho threshold (its YAML), or None to use agent.yaml's default."""

    def step_limit(self) -> int | None:
        """The world's own step limit, or None for agent.yaml's."""


class OdometryIntegrator:
    """L and R of eq. 3.7 from successive odometry poses: distance driven [m] and absolute
    angle turned [rad]. A step longer than max_step_m is a reset (odometry restarted), not
    motion."""

    def __init__(self, max_step_m: float = 1.0) -> None:
        self.max_step_m = max_step_m
        self.length_m = self.rotation_rad = 0.0
        self.last: tuple[float, float, float] | None = None

    def add(self, x: float, y: float, yaw: float) -> None:
        if self.last is not None:
            step = math.hypot(x - self.last[0], y - self.last[1])
            if step < self.max_step_m:
                self.length_m += step
                self.rotation_rad += abs(math.remainder(yaw - self.last[2], 2.0 * math.pi))
        self.last = (x, y, yaw)

    def clear(self) -> None:
        """Totals back to zero; the next pose still counts from the last one."""
        self.length_m = self.rotation_rad = 0.0

    def restart(self) -> None:
        """Forget the last pose: the next one starts a new stretch (a reset, a gap)."""
        self.last = None


def odometry_between(
    poses: Iterable[tuple[float, float, float, float]], t0_s: float, t1_s: float
) -> tuple[float, float]:
    """L [m] and R [rad] over the stamped odometry poses (t [s], x, y, yaw) with
    t0_s <= t <= t1_s, in time order. A goal's count: from its stamp to its result's stamp,
    the same for the decision node live and for analyze_bag reading a bag."""
    odometry = OdometryIntegrator()
    for t, x, y, yaw in poses:
        if t0_s <= t <= t1_s:
            odometry.add(x, y, yaw)
    return odometry.length_m, odometry.rotation_rad


def map_after(
    stamps_s: Sequence[float], after_s: float, wait_s: float, now_s: float = math.inf
) -> int | None:
    """Which map (index into time-ordered stamps [s]) scores a goal whose result came at
    after_s: the first stamped in (after_s, after_s + wait_s]; once the clock now_s has passed
    that window with none, the last one stamped at or before after_s. None while undecided (or
    no map at all). The decision node's rule live, and analyze_bag's on a bag."""
    for i, t in enumerate(stamps_s):
        if after_s < t <= after_s + wait_s:
            return i
    if now_s < after_s + wait_s:
        return None
    before = [i for i, t in enumerate(stamps_s) if t <= after_s]
    return before[-1] if before else None


def n_actions(cfg: AgentConfig) -> int:
    """Size of the action grid: fixed by the window, whatever the map (eq. 3.3)."""
    return ActionSpace(cfg, Window.centered(cfg, (0.0, 0.0))).n


def reachable_free_area_m2(
    grid: np.ndarray, resolution_m: float, origin_xy_m: tuple[float, float], start_xy_m
) -> float:
    """Area of the 8-connected free region (value 0) holding start_xy_m [m^2].

    If the start cell is not free (a pose between cells), the nearest free cell's region is
    used. grid: the world's int8 ground truth.
    """
    free = grid == 0
    if not free.any():
        raise ValueError("the world has no free cells")
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), bool))
    col = int(math.floor((start_xy_m[0] - origin_xy_m[0]) / resolution_m))
    row = int(math.floor((start_xy_m[1] - origin_xy_m[1]) / resolution_m))
    inside = 0 <= row < grid.shape[0] and 0 <= col < grid.shape[1]
    if not inside or labels[row, col] == 0:
        rows, cols = np.nonzero(free)
        i = int(np.argmin((rows - row) ** 2 + (cols - col) ** 2))
        row, col = int(rows[i]), int(cols[i])
    return float(np.count_nonzero(labels == labels[row, col]) * resolution_m**2)


def path_lengths_m(
    view: MapView, from_xy_m: Sequence[float], occupied_threshold: int
) -> np.ndarray:
    """float32 [H, W]: the length of the shortest path from a map-frame point to every cell
    through known free cells, by the planner's 8-connected moves with the footprint's clearance
    (nav's costmap defaults) [m]; inf where none leads (unknown space, another component)."""
    from explore import _core

    options = _core.CostmapOptions()
    options.unknown_is_traversable = False
    options.inflation_radius_m = 0.0  # lengths, not costs
    options.occupied_threshold = occupied_threshold
    costmap = _core.Costmap(options)
    costmap.set_map(_core.GridMap(view.grid, view.resolution_m, *view.origin_xy_m))
    planner_options = _core.AStarOptions()
    planner_options.cost_factor = 0.0
    planner_options.time_budget_s = 0.0
    res, (ox, oy) = view.resolution_m, view.origin_xy_m
    start = np.array([math.floor((from_xy_m[0] - ox) / res), math.floor((from_xy_m[1] - oy) / res)])
    return _core.AStarPlanner(planner_options).costs_from(costmap, start) * np.float32(res)


class Episode:
    """The decision loop's bookkeeping for one backend; see the module docstring."""

    def __init__(self, cfg: AgentConfig, backend: Backend) -> None:
        self.cfg = cfg
        self.backend = backend
        self.obs: Observation | None = None

    def start(self) -> np.ndarray:
        """Reset the backend and return the first state."""
        self.obs = self.backend.reset()
        self.start_pose = self.obs.pose
        self.window = Window.centered(self.cfg, self.obs.pose[:2])
        self.actions = ActionSpace(self.cfg, self.window)
        # Spent goals in the map frame: they outlive a window that moves.
        self.spent_xy: list[tuple[float, float]] = []
        self.truth_area_m2 = self.backend.truth_free_area_m2()
        self.rho_done = completion_ratio(
            self.cfg, self.backend.world_name, self.backend.completion_ratio()
        )
        self.step_limit = step_limit(self.cfg, self.backend.step_limit())
        self.t = 0
        self.history: list[tuple[float, float]] = [self.obs.pose[:2]]
        self.trajectory: list[tuple[float, float]] = [self.obs.pose[:2]]
        self.goals: list[tuple[float, float, str]] = []
        self.spent = np.zeros(self.actions.n, bool)  # see ActionConfig.spent_gain_nat_m2
        self.length_m = self.rotation_rad = self.path_cost = 0.0
        self.ret = 0.0
        self.entropy_reduction = 0.0
        self.start_time_s = self.obs.sim_time_s
        return self.state()

    def state(self) -> np.ndarray:
        m = self.obs.map
        return encode_state(
            m.grid,
            m.resolution_m,
            m.origin_xy_m,
            self.obs.pose,
            self.history,
            self.cfg,
            self.window,
        )

    def valid_mask(self) -> np.ndarray:
        """bool [n]: valid targets on the current map that are not spent; with
        actions.frontier_targets_only, those next to a long frontier (frontier_min_size_m) if
        there are any, else those next to any frontier, else all."""
        m = self.obs.map
        if not self.cfg.actions.frontier_targets_only:
            return self.actions.valid_mask(m.grid, m.resolution_m, m.origin_xy_m) & ~self.spent
        valid, near_long, near = self.actions.target_masks(m.grid, m.resolution_m, m.origin_xy_m)
        valid &= ~self.spent
        # Walls drawn with gaps leave short frontiers beside unknown space no robot enters, so
        # long ones come first; but once none is left, a short one may still hide a room (an
        # opening seen at a grazing angle), which every valid target would only find by luck.
        for tier in (near_long, near):
            if (valid & tier).any():
                return valid & tier
        return valid

    def acting_mask(self, valid_only: bool) -> np.ndarray:
        """bool [n]: what a greedy host lets an agent pick: valid targets only, or (for an agent
        trained without masks) every action that is not spent."""
        return self.valid_mask() if valid_only else ~self.spent

    def target_distances_m(self) -> np.ndarray:
        """float [n]: path length from the robot to each action point through known free space
        (path_lengths_m) [m]; inf where none leads."""
        m = self.obs.map
        lengths = path_lengths_m(m, self.obs.pose[:2], self.cfg.grid.occupied_threshold)
        return self.actions.values_at_points(lengths, m.resolution_m, m.origin_xy_m, np.inf)

    def acting_bias(self, cost_per_m: float) -> np.ndarray | None:
        """float [n]: what a greedy host adds to Q, -cost_per_m x target_distances_m (the
        agent's ActionConfig.distance_cost_per_m); a target no path leads to ranks as if it lay
        beyond the farthest one that has a path, by its straight-line distance. None for 0."""
        if cost_per_m <= 0:
            return None
        d = self.target_distances_m()
        reachable = np.isfinite(d)
        p, pose = self.actions.points, self.obs.pose
        straight = np.hypot(p[:, 0] - pose[0], p[:, 1] - pose[1])
        farthest = d[reachable].max() if reachable.any() else 0.0
        return -cost_per_m * np.where(reachable, d, farthest + straight)

    def rho(self) -> float | None:
        if self.truth_area_m2 is None:
            return None
        m = self.obs.map
        return exploration_rate(
            m.grid, m.resolution_m, self.truth_area_m2, self.cfg.grid.occupied_threshold
        )

    def step(self, action: int) -> tuple[np.ndarray, StepResult, dict[str, Any]]:
        """One decision: goal of action (eq. 3.16, 3.17), navigate if valid, reward, metrics."""
        return self.step_to(self.actions.goal(action, self.obs.pose))

    def step_to(
        self, goal: tuple[float, float, float]
    ) -> tuple[np.ndarray, StepResult, dict[str, Any]]:
        """One decision to any goal (x, y, yaw) in the map frame (baselines use frontier cells);
        classified (by the map alone: the window bounds only the action grid), navigated and
        rewarded exactly like an action's goal."""
        before = self.obs
        m = before.map
        cls = self.actions.classify_points(
            [goal[:2]], m.grid, m.resolution_m, m.origin_xy_m, within_window=False
        )
        target = TARGET_NAMES[int(cls[0])]
        if target == "valid":
            nav, self.obs = self.backend.navigate(goal)
        else:
            nav = NavResult("succeeded", reason=f"target {target}: not sent")
        after = self.obs.map
        if after.resolution_m != m.resolution_m:
            raise ValueError("the map resolution changed within an episode")
        rho = self.rho()
        # The entropy reduction counts known cells, so the two grids may differ in extent.
        result = step_reward(
            self.cfg,
            m.grid,
            after.grid,
            m.resolution_m,
            target=target,
            nav=nav.status,
            length_m=nav.length_m,
            rotation_rad=nav.rotation_rad,
            rho=rho,
            completion_ratio=self.rho_done,
            step=self.t,
            step_limit=self.step_limit,
        )
        self.t += 1
        self.length_m += nav.length_m
        self.rotation_rad += nav.rotation_rad
        self.path_cost += result.path_cost
        self.entropy_reduction += result.entropy_reduction
        self.ret += result.reward
        self.history.append(self.obs.pose[:2])
        self.trajectory += nav.trajectory or [self.obs.pose[:2]]
        self.goals.append((goal[0], goal[1], target))
        gain = self.cfg.actions.spent_gain_nat_m2
        reached = target == "valid" and nav.status == "succeeded"
        if reached and result.entropy_reduction < gain and self.window.in_area(*goal[:2]):
            self.spent[self.actions.index(goal[0], goal[1])] = True
            self.spent_xy.append((goal[0], goal[1]))
        radius = self.cfg.actions.failed_goal_radius_m
        if target == "valid" and nav.status != "succeeded" and radius > 0:
            p = self.actions.points
            around = np.hypot(p[:, 0] - goal[0], p[:, 1] - goal[1]) <= radius
            self.spent |= around
            self.spent_xy += [(float(x), float(y)) for x, y in p[around]]
        if self.cfg.state.window_follows_robot:
            self._follow_robot()
        info = self.metrics(rho) | {
            "goal": goal,
            "target": target,
            "nav": nav.status,
            "nav_reason": nav.reason,
            "outcome": str(result.outcome),
            "collision": result.outcome is Outcome.COLLISION,
        }
        return self.state(), result, info

    def _follow_robot(self) -> None:
        """Centre the window on the robot, moved from the start by whole action spacings: the
        action points keep their map positions, and the spent ones stay spent."""
        s = self.cfg.actions.spacing_m
        cx, cy = self.start_pose[:2]
        x, y = self.obs.pose[:2]
        # Half up, not to even: the robot stands at an action point, half a spacing off.
        center = (cx + math.floor((x - cx) / s + 0.5) * s, cy + math.floor((y - cy) / s + 0.5) * s)
        self.window = Window.centered(self.cfg, center)
        self.actions = ActionSpace(self.cfg, self.window)
        self.spent = np.zeros(self.actions.n, bool)
        for gx, gy in self.spent_xy:
            if self.window.in_area(gx, gy):
                self.spent[self.actions.index(gx, gy)] = True

    def metrics(self, rho: float | None = None) -> dict[str, Any]:
        """The episode's totals so far (thesis 4.3.2): rho, L, R, S, entropy reduction, eta."""
        return {
            "rho": self.rho() if rho is None else rho,
            "path_length_m": self.length_m,
            "rotation_rad": self.rotation_rad,
            "path_cost": self.path_cost,
            "entropy_reduction": self.entropy_reduction,
            "efficiency": self.entropy_reduction / self.path_cost if self.path_cost > 0 else 0.0,
            "sim_time_s": self.obs.sim_time_s - self.start_time_s,
        }
