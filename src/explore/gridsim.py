"""A grid model of exploration: no physics, SLAM or local planner.

The robot walks the global planner's path (nav's costmap and A*, unknown space traversable as in
`config/nav.yaml`) on the map it knows, and senses by casting rays through the world's ground
truth every `sense_every_m` of path. Cells are `resolution_m` (the world's cells pooled, free
only where all are free). An episode ends as `evaluate`'s do: at `completion_ratio` of the
reachable free area known, after `decision_limit` goals or `path_limit_m` of path.

It runs a DungeonMap episode in a fraction of a second, thousands of times faster than the core
backend, so it answers questions the full stack is too slow for, such as what a policy could
gain by looking ahead: `lookahead_goal` simulates, for each of the baseline's best k frontiers,
driving there and then following the baseline to the end, with the ground truth (knowledge no
robot has), and picks the shortest. Against the baseline that bounds what a policy choosing
among the same frontiers could save. Paths here are shorter than the full stack's (no TEB
curves, no back-offs, no SLAM noise), so compare policies with each other, not with `evaluate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from explore import _core
from explore.decision.state import frontier_cells
from explore.exploration import MapView, NavResult, Observation
from explore.policies import Frontier, FrontierPolicy, frontier_clusters

FREE, OCCUPIED, UNKNOWN = 0, 100, -1  # GridMap values


@dataclass
class GridSimOptions:
    resolution_m: float = 0.2  # model cell: a whole multiple of the world's cell [m]
    lidar_range_m: float = 10.0  # config/sim.yaml's lidar [m]
    num_beams: int = 360  # rays per scan, over 360 degrees
    sense_every_m: float = 0.4  # path between scans [m]
    completion_ratio: float = 0.95  # known / reachable free area that ends an episode
    explored_goal_radius_m: float = 0.0  # nav.yaml's rule (0: every goal driven to its end) [m]
    goal_clearance_m: float = 0.15  # goals this far from known obstacles, as the agent's [m]
    decision_limit: int = 128  # goals per episode
    path_limit_m: float = 1000.0  # path per episode [m]
    max_replans: int = 20  # per goal, when the path ahead turns out blocked

    @classmethod
    def from_env_options(cls, env_options: _core.ExploreEnvOptions | None) -> GridSimOptions:
        """The defaults with the navigator's explored_goal_radius_m of the in-process options
        (config.load_env_options: nav.yaml and the tools' --nav_set)."""
        radius = env_options.nav.explored_goal_radius_m if env_options is not None else 0.0
        return cls(explored_goal_radius_m=radius)


def pooled_free(world_map: _core.GridMap, resolution_m: float) -> np.ndarray:
    """bool [H, W] at resolution_m: free where every world cell inside is free."""
    f = resolution_m / world_map.resolution_m
    if abs(f - round(f)) > 1e-6 or round(f) < 1:
        raise ValueError(
            f"gridsim: resolution_m {resolution_m} is not a whole multiple of the"
            f" world's {world_map.resolution_m} m cells"
        )
    f = round(f)
    cells = np.asarray(world_map.cells)
    h, w = cells.shape[0] // f, cells.shape[1] // f
    return (cells[: h * f, : w * f] == FREE).reshape(h, f, w, f).all(axis=(1, 3))


class GridExploration:
    """One episode's state: the truth, the known grid, the robot's cell and the path so far."""

    def __init__(
        self,
        world: str | Path | _core.World,
        options: GridSimOptions | None = None,
        start_xy_m: tuple[float, float] | None = None,
    ) -> None:
        """world: a world YAML or a loaded world; start_xy_m: default the world's first start
        pose."""
        self.o = options or GridSimOptions()
        w = world if isinstance(world, _core.World) else _core.load_world(str(world))
        m = w.map
        self.free = pooled_free(m, self.o.resolution_m)
        self.origin_xy_m = (m.origin_x_m, m.origin_y_m)
        if start_xy_m is None:
            if not w.start_poses:
                raise ValueError(f"gridsim: {w.yaml_path} has no start pose; pass start_xy_m")
            start_xy_m = (w.start_poses[0].x, w.start_poses[0].y)
        self.cell = self.to_cell(start_xy_m)
        # 4-connected: the planner's diagonal steps need both side cells free (no corner
        # cutting), so a region joined only by a diagonal cannot be reached.
        labels, _ = ndimage.label(self.free)
        if not self.free[self.cell]:
            raise ValueError(f"gridsim: start {start_xy_m} is not in free space at this resolution")
        self.reachable = labels == labels[self.cell]
        self.n_reachable = int(self.reachable.sum())
        self.known = np.full(self.free.shape, UNKNOWN, np.int8)
        self.path_m = 0.0
        self.rotation_rad = 0.0  # heading changes along the paths driven [rad]
        self.heading_rad = 0.0
        self._scan_cell = self.cell
        self.trajectory: list[tuple[float, float]] = []  # scan positions of the last goal [m]
        self.decisions = 0
        angles = np.linspace(0.0, 2.0 * np.pi, self.o.num_beams, endpoint=False)
        # Half a cell apart: consecutive samples then differ by at most one row and one
        # column, which sense() relies on to find the cell a ray crosses between them.
        steps = np.arange(0.0, self.o.lidar_range_m / self.o.resolution_m, 0.5)
        self._ray_dy = np.sin(angles)[:, None] * steps[None, :]
        self._ray_dx = np.cos(angles)[:, None] * steps[None, :]
        self._planner = _core.AStarPlanner(_core.AStarOptions())
        # nav's costmap, but no lethal ring around obstacles: the hull's radius (0.11 m) is
        # less than a model cell, and pooling already thickens walls by up to a cell.
        self._costmap_options = _core.CostmapOptions()
        self._costmap_options.inscribed_radius_m = 0.0
        self.sense()

    def copy(self) -> GridExploration:
        """An independent copy (the truth and ray tables shared, read only)."""
        c = GridExploration.__new__(GridExploration)
        c.__dict__.update(self.__dict__)
        c.known = self.known.copy()
        c.trajectory = list(self.trajectory)
        return c

    def to_cell(self, xy_m) -> tuple[int, int]:
        """(row, col) of a map-frame point."""
        r = self.o.resolution_m
        return (
            int(math.floor((xy_m[1] - self.origin_xy_m[1]) / r)),
            int(math.floor((xy_m[0] - self.origin_xy_m[0]) / r)),
        )

    def to_xy(self, cell) -> tuple[float, float]:
        r = self.o.resolution_m
        return (
            self.origin_xy_m[0] + (cell[1] + 0.5) * r,
            self.origin_xy_m[1] + (cell[0] + 0.5) * r,
        )

    def sense(self) -> None:
        """One 360-degree scan from the robot's cell: cells up to the first obstacle on each ray
        become free, the obstacle occupied; the edge of the world stops a ray. Every cell a ray
        crosses counts: where two samples (half a cell apart) differ in both row and column,
        the cell the ray passes between them is taken too, so no ray slips through a diagonal
        wall."""
        h, w = self.free.shape
        fy = self.cell[0] + 0.5 + self._ray_dy
        fx = self.cell[1] + 0.5 + self._ray_dx
        ys, xs = np.floor(fy).astype(np.int64), np.floor(fx).astype(np.int64)
        # Each sample's predecessor on its ray; the first (the robot's cell) is its own.
        py, px, pfy, pfx = (np.concatenate([a[:, :1], a[:, :-1]], axis=1) for a in (ys, xs, fy, fx))
        # The cell between consecutive samples (Amanatides and Woo): the ray leaves the first
        # across the row or the column boundary, whichever it reaches first.
        diagonal = (ys != py) & (xs != px)
        with np.errstate(divide="ignore", invalid="ignore"):
            ty = (np.maximum(ys, py) - pfy) / (fy - pfy)
            tx = (np.maximum(xs, px) - pfx) / (fx - pfx)
        column_first = tx < ty
        my = np.where(diagonal & column_first, py, ys)
        mx = np.where(diagonal & ~column_first, px, xs)
        # Interleaved: the cell between samples k - 1 and k, then sample k's.
        ys = np.stack([my, ys], axis=2).reshape(ys.shape[0], -1)
        xs = np.stack([mx, xs], axis=2).reshape(xs.shape[0], -1)
        inside = (ys >= 0) & (ys < h) & (xs >= 0) & (xs < w)
        ys, xs = np.clip(ys, 0, h - 1), np.clip(xs, 0, w - 1)
        blocked = ~self.free[ys, xs] | ~inside
        first = np.where(blocked.any(1), blocked.argmax(1), blocked.shape[1])
        k = np.arange(blocked.shape[1])[None, :]
        seen = k < first[:, None]
        self.known[ys[seen], xs[seen]] = FREE
        hit = (k == first[:, None]) & inside
        self.known[ys[hit], xs[hit]] = OCCUPIED

    def rho(self) -> float:
        """Known free / reachable free."""
        return float(np.count_nonzero((self.known == FREE) & self.reachable)) / self.n_reachable

    def finished(self) -> bool:
        return (
            self.rho() >= self.o.completion_ratio
            or self.decisions >= self.o.decision_limit
            or self.path_m >= self.o.path_limit_m
        )

    def frontiers(self) -> list[Frontier]:
        """The known grid's frontier clusters, goals clear of known obstacles."""
        clear = ndimage.distance_transform_edt(self.known != OCCUPIED) * self.o.resolution_m

        def valid(points: np.ndarray) -> np.ndarray:
            r = self.o.resolution_m
            cols = np.floor((points[:, 0] - self.origin_xy_m[0]) / r).astype(np.int64)
            rows = np.floor((points[:, 1] - self.origin_xy_m[1]) / r).astype(np.int64)
            return (self.known[rows, cols] == FREE) & (clear[rows, cols] >= self.o.goal_clearance_m)

        robot = self.to_xy(self.cell)
        return frontier_clusters(
            self.known, OCCUPIED, self.o.resolution_m, self.origin_xy_m, robot, valid
        )

    def _target_explored(self, goal: tuple[int, int]) -> bool:
        """nav's explored_goal_radius_m rule: the goal cell known, no frontier cell near it."""
        if self.known[goal] == UNKNOWN:
            return False
        n = int(math.ceil(self.o.explored_goal_radius_m / self.o.resolution_m))
        r0, c0 = max(0, goal[0] - n - 1), max(0, goal[1] - n - 1)
        # One cell wider than the radius, so the cells within it see all their neighbours.
        patch = self.known[r0 : goal[0] + n + 2, c0 : goal[1] + n + 2]
        rows, cols = np.nonzero(frontier_cells(patch, OCCUPIED))
        rows, cols = rows + r0, cols + c0
        return not np.any((rows - goal[0]) ** 2 + (cols - goal[1]) ** 2 <= n * n)

    def _turn_towards_cell(self) -> None:
        """Heading and rotation from the last scan's cell to this one: the chord, not the
        8-connected steps, whose zigzag a real robot's controller smooths out."""
        dr, dc = self.cell[0] - self._scan_cell[0], self.cell[1] - self._scan_cell[1]
        if dr or dc:
            heading = math.atan2(dr, dc)
            self.rotation_rad += abs(math.remainder(heading - self.heading_rad, 2.0 * math.pi))
            self.heading_rad = heading
        self._scan_cell = self.cell

    def navigate(self, goal_xy_m) -> bool:
        """Drives to a goal along planned paths, sensing on the way; replans when the path ahead
        turns out blocked. Returns whether the robot moved. Counts as one decision."""
        self.decisions += 1
        self.trajectory = []
        goal = self.to_cell(goal_xy_m)
        before = self.path_m
        rule = self.o.explored_goal_radius_m > 0.0
        since_scan = 0.0
        for _ in range(self.o.max_replans):
            costmap = _core.Costmap(self._costmap_options)
            costmap.set_map(_core.GridMap(self.known, self.o.resolution_m, *self.origin_xy_m))
            plan = self._planner.plan_cells(
                costmap,
                np.array([self.cell[1], self.cell[0]], np.int32),
                np.array([goal[1], goal[0]], np.int32),
            )
            if plan.status != _core.PlanStatus.SUCCESS:
                break
            path = [(int(c[1]), int(c[0])) for c in plan.cells]
            replan = False
            for k in range(1, len(path)):
                step = self.o.resolution_m * (
                    math.sqrt(2.0)
                    if path[k][0] != path[k - 1][0] and path[k][1] != path[k - 1][1]
                    else 1.0
                )
                self.cell = path[k]
                self.path_m += step
                since_scan += step
                if since_scan < self.o.sense_every_m and k < len(path) - 1:
                    continue
                since_scan = 0.0
                self._turn_towards_cell()
                self.sense()
                self.trajectory.append(self.to_xy(self.cell))
                if self.rho() >= self.o.completion_ratio or (rule and self._target_explored(goal)):
                    return self.path_m > before
                if any(self.known[c] == OCCUPIED for c in path[k + 1 : k + 16]):
                    replan = True
                    break
            if not replan:
                break
        return self.path_m > before


def greedy_goal(sim: GridExploration, policy: FrontierPolicy) -> Frontier | None:
    """The frontier baseline's choice."""
    ranked = policy.ranked(sim.frontiers())
    return ranked[0] if ranked else None


def step(sim: GridExploration, policy: FrontierPolicy, frontier: Frontier) -> None:
    """Drives to a frontier; a goal that moves nothing or reveals nothing is blacklisted, as the
    baseline's feedback does."""
    known = np.count_nonzero(sim.known != UNKNOWN)
    moved = sim.navigate(frontier.goal_xy)
    if not moved or np.count_nonzero(sim.known != UNKNOWN) == known:
        policy.blacklist.append(frontier.goal_xy)


def run_policy(
    sim: GridExploration,
    policy: FrontierPolicy,
    choose: Callable[[GridExploration, FrontierPolicy], Frontier | None],
) -> GridExploration:
    """Drives to choose's frontiers until the episode ends or it returns None."""
    while not sim.finished():
        f = choose(sim, policy)
        if f is None:
            break
        step(sim, policy, f)
    return sim


def run_greedy(sim: GridExploration, policy: FrontierPolicy) -> GridExploration:
    """Follows the baseline."""
    return run_policy(sim, policy, greedy_goal)


def continuation_m(sim: GridExploration, policy: FrontierPolicy, frontier: Frontier) -> float:
    """Path from now to the end of the episode when driving to frontier and then following the
    baseline, on a copy; inf when that episode does not complete."""
    trial, trial_policy = sim.copy(), FrontierPolicy(policy.o)
    trial_policy.blacklist = list(policy.blacklist)
    step(trial, trial_policy, frontier)
    run_greedy(trial, trial_policy)
    return trial.path_m - sim.path_m if trial.rho() >= trial.o.completion_ratio else math.inf


def lookahead_goal(sim: GridExploration, policy: FrontierPolicy, k: int) -> Frontier | None:
    """Among the baseline's best k frontiers, the one whose continuation is shortest (ties: the
    baseline's order). The baseline's own choice is a candidate and the baseline is
    deterministic, so an episode of these choices is never longer than the baseline's
    (rollout improvement, Bertsekas 1997)."""
    ranked = policy.ranked(sim.frontiers())[:k]
    if not ranked:
        return None
    costs = [continuation_m(sim, policy, f) for f in ranked]
    return ranked[int(np.argmin(costs))]


def run_lookahead(sim: GridExploration, policy: FrontierPolicy, k: int) -> GridExploration:
    return run_policy(sim, policy, lambda s, p: lookahead_goal(s, p, k))


NOMINAL_SPEED_MPS = 0.5  # the model's clock: path / this speed [m/s]


class GridBackend:
    """explore.exploration.Backend over the grid model, so `Episode` and every policy run on it
    unchanged (`evaluate --backend grid`). Map and poses are in the world's frame; the map is
    the model's known grid. start_mode: '' the world's first start pose, 'random' a free cell
    at least 0.5 m from walls in the largest free region (seeded, a new one per reset)."""

    def __init__(
        self,
        worlds: str | Path | Sequence[Path],
        options: GridSimOptions | None = None,
        start_mode: str = "",
        seed: int = 0,
    ) -> None:
        """worlds: one world (name or YAML), or several, one drawn per reset (seeded)."""
        if start_mode not in ("", "random"):
            raise ValueError(f"gridsim: start_mode must be '' or 'random', not '{start_mode}'")
        from explore import config

        if isinstance(worlds, (str, Path)):
            worlds = [config.resolve_world(worlds)]
        if not worlds:
            raise ValueError("gridsim: no worlds")
        self.worlds = worlds  # a Sequence: gen:A:B sets write each world on first use
        self.options = options or GridSimOptions()
        self.start_mode = start_mode
        self.rng = np.random.default_rng(seed)
        self._select(Path(self.worlds[0]))
        self.sim: GridExploration | None = None

    def _select(self, path: Path) -> None:
        self.path = path
        self.world_name = path.stem
        self._world = _core.load_world(str(path))

    def _random_start(self) -> tuple[float, float]:
        m, r = self._world.map, self.options.resolution_m
        free = pooled_free(m, r)
        labels, _ = ndimage.label(free)
        largest = labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1
        rows, cols = np.nonzero(largest & (ndimage.distance_transform_edt(free) * r >= 0.5))
        if len(rows) == 0:
            raise ValueError(f"gridsim: {self.path} has no cell 0.5 m clear of walls")
        k = int(self.rng.integers(len(rows)))
        return (m.origin_x_m + (cols[k] + 0.5) * r, m.origin_y_m + (rows[k] + 0.5) * r)

    def _observe(self) -> Observation:
        sim = self.sim
        xy = sim.to_xy(sim.cell)
        return Observation(
            MapView(sim.known.copy(), sim.o.resolution_m, sim.origin_xy_m),
            (xy[0], xy[1], sim.heading_rad),
            sim.path_m / NOMINAL_SPEED_MPS,
        )

    def reset(self) -> Observation:
        if len(self.worlds) > 1:
            self._select(Path(self.worlds[int(self.rng.integers(len(self.worlds)))]))
        start = self._random_start() if self.start_mode == "random" else None
        self.sim = GridExploration(self._world, self.options, start_xy_m=start)
        if start is None and self._world.start_poses:
            self.sim.heading_rad = self._world.start_poses[0].yaw
        return self._observe()

    def navigate(self, goal: tuple[float, float, float]) -> tuple[NavResult, Observation]:
        sim = self.sim
        if sim is None:
            raise RuntimeError("gridsim: navigate before reset")
        length0, rotation0 = sim.path_m, sim.rotation_rad
        moved = sim.navigate(goal[:2])
        length = sim.path_m - length0
        nav = NavResult(
            "succeeded" if moved else "failed",
            "" if moved else "no path",
            length,
            sim.rotation_rad - rotation0,
            length / NOMINAL_SPEED_MPS,
            list(sim.trajectory),
        )
        return nav, self._observe()

    def truth_free_area_m2(self) -> float | None:
        return self.sim.n_reachable * self.options.resolution_m**2 if self.sim else None

    def completion_ratio(self) -> float | None:
        return self._world.completion_ratio

    def step_limit(self) -> int | None:
        return self._world.step_limit or None
