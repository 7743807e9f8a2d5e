"""The action space: goal points on a grid over the window (thesis 3.3.2, eq. 3.3, 3.16, 3.17).

Points lie every T = actions.spacing_m metres over the state's Window, at the centres of the
T x T cells: point (ix, iy) is (x0 + (ix + 1/2) T, y0 + (iy + 1/2) T). N_A = floor(W / T) *
floor(H / T) (eq. 3.3) is fixed by the window, not by the map, so one network serves every map
that fits (thesis 4.4.4: the action space is fixed to the largest map; padding is invalid).

Index n_a = iy * nx + ix (eq. 3.16, whose width/height symbols are mixed up in the thesis,
resolved so that the index is the row-major position in the [ny, nx] action image, the same
layout as the state image: a per-cell Q-map is then a reshape). Cell centres rather than the
thesis's x0 + i T keep the first row and column off the map border, which is always wall.

Validity before navigation (eq. 3.10, figure 3.7): a target is an obstacle when it lies in the
padding or within obstacle_clearance_m of an occupied cell (the hull's half-diagonal is 0.14 m),
unknown when its cell is unknown or beyond the grid, unless it is within frontier_radius_m of a
frontier cell (thesis 4.4.3: unknown targets next to the boundary are allowed; 0 disables).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.ndimage import distance_transform_edt

from explore.decision.config import AgentConfig
from explore.decision.state import Window, frontier_cells, long_frontiers

VALID, UNKNOWN, OBSTACLE = 0, 1, 2  # target classes of classify()
TARGET_NAMES = {VALID: "valid", UNKNOWN: "unknown", OBSTACLE: "obstacle"}


def point_cells(
    points: np.ndarray, shape: tuple[int, ...], resolution_m: float, origin_xy_m: Sequence[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row, col, on): the cell of each map-frame point [m] of points [n, 2] on a grid of shape
    (H, W), and whether it lies on the grid."""
    col = np.floor((points[:, 0] - origin_xy_m[0]) / resolution_m).astype(np.int64)
    row = np.floor((points[:, 1] - origin_xy_m[1]) / resolution_m).astype(np.int64)
    on = (col >= 0) & (col < shape[1]) & (row >= 0) & (row < shape[0])
    return row, col, on


class ActionSpace:
    """Goal points over a Window; see the module docstring."""

    def __init__(self, cfg: AgentConfig, window: Window) -> None:
        self.cfg = cfg
        self.window = window
        t = cfg.actions.spacing_m
        self.spacing_m = t
        self.nx = int(math.floor(window.size_xy_m[0] / t + 1e-9))
        self.ny = int(math.floor(window.size_xy_m[1] / t + 1e-9))
        self.n = self.nx * self.ny
        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny))
        x0, y0 = window.origin_xy_m
        self.points = np.stack(  # [n, 2], row n_a is action n_a
            [x0 + (ix.ravel() + 0.5) * t, y0 + (iy.ravel() + 0.5) * t], axis=1
        )

    @classmethod
    def for_grid(
        cls, cfg: AgentConfig, shape: tuple[int, int], resolution_m: float, origin_xy_m: Sequence
    ) -> ActionSpace:
        """The action space over Window.for_grid (the grid is the whole map)."""
        return cls(cfg, Window.for_grid(cfg, shape, resolution_m, origin_xy_m))

    def goal(self, index: int, pose: Sequence[float]) -> tuple[float, float, float]:
        """(x, y, yaw) of action index (eq. 3.16); yaw points from the robot to the target
        (eq. 3.17, atan2, so all four quadrants), or keeps the robot's yaw if it is there."""
        if not 0 <= index < self.n:
            raise IndexError(f"action {index} outside [0, {self.n})")
        x, y = self.points[index]
        dx, dy = x - pose[0], y - pose[1]
        yaw = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-9 else float(pose[2])
        return float(x), float(y), yaw

    def index(self, x: float, y: float) -> int:
        """The action whose T x T cell holds (x, y), clamped to the grid (inverse of goal)."""
        x0, y0 = self.window.origin_xy_m
        ix = min(max(int(math.floor((x - x0) / self.spacing_m)), 0), self.nx - 1)
        iy = min(max(int(math.floor((y - y0) / self.spacing_m)), 0), self.ny - 1)
        return iy * self.nx + ix

    def classify(
        self, grid: np.ndarray, resolution_m: float, origin_xy_m: Sequence[float]
    ) -> np.ndarray:
        """int8 [n]: VALID, UNKNOWN or OBSTACLE for every action on this grid (eq. 3.10)."""
        return self.classify_points(self.points, grid, resolution_m, origin_xy_m)

    def classify_points(
        self,
        points: np.ndarray,
        grid: np.ndarray,
        resolution_m: float,
        origin_xy_m: Sequence[float],
        within_window: bool = True,
    ) -> np.ndarray:
        """int8 [len(points)]: the class of any map-frame points [m] by the rules of eq. 3.10.

        within_window=False: points outside the window are judged by the map alone (goals of
        policies that do not use the action grid); otherwise they are padding (obstacle)."""
        return self._classify(points, grid, resolution_m, origin_xy_m, within_window, False)[0]

    def values_at_points(
        self, values: np.ndarray, resolution_m: float, origin_xy_m: Sequence[float], fill: float
    ) -> np.ndarray:
        """float [n]: a per-cell array [H, W] of a grid read at each action point; fill where
        the point lies beyond the grid."""
        row, col, on = point_cells(self.points, values.shape, resolution_m, origin_xy_m)
        out = np.full(self.n, fill, np.float64)
        out[on] = values[row[on], col[on]]
        return out

    def valid_mask(
        self, grid: np.ndarray, resolution_m: float, origin_xy_m: Sequence[float]
    ) -> np.ndarray:
        """bool [n]: True where the target is valid (for act(mask=...))."""
        return self.classify(grid, resolution_m, origin_xy_m) == VALID

    def target_masks(
        self, grid: np.ndarray, resolution_m: float, origin_xy_m: Sequence[float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(valid, near a long frontier, near a frontier), bool [n] each, from one pass over
        the grid: valid_mask, and True where the target lies within frontier_radius_m of a
        frontier cell of the window (eq. 3.10's rescue radius), of a cluster at least
        frontier_min_size_m long for the first; with frontier_targets_known, known targets
        only. All False without frontiers."""
        classes, near_long, near = self._classify(
            self.points, grid, resolution_m, origin_xy_m, True, True
        )
        return classes == VALID, near_long, near

    def frontier_mask(
        self, grid: np.ndarray, resolution_m: float, origin_xy_m: Sequence[float]
    ) -> np.ndarray:
        """bool [n]: the targets near a long frontier of target_masks."""
        return self.target_masks(grid, resolution_m, origin_xy_m)[1]

    def _classify(
        self,
        points: np.ndarray,
        grid: np.ndarray,
        resolution_m: float,
        origin_xy_m: Sequence[float],
        within_window: bool,
        frontier_needed: bool,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The classes of points (classify_points) and whether each lies within
        frontier_radius_m of a frontier cell of a long cluster and of any (target_masks; all
        False unless frontier_needed)."""
        a = self.cfg.actions
        thr = self.cfg.grid.occupied_threshold
        points = np.asarray(points, np.float64).reshape(-1, 2)
        out = np.full(len(points), UNKNOWN, np.int8)
        near = np.zeros(len(points), bool)
        row, col, on = point_cells(points, grid.shape, resolution_m, origin_xy_m)
        r, c = row[on], col[on]
        values = grid[r, c]
        known = values >= 0
        status = np.where(known, VALID, UNKNOWN).astype(np.int8)
        occupied = grid >= thr
        if occupied.any():
            # Distance from each cell centre to the nearest occupied cell centre [m].
            d_occ = distance_transform_edt(~occupied) * resolution_m
            status[d_occ[r, c] <= a.obstacle_clearance_m] = OBSTACLE
        if a.frontier_radius_m > 0 or frontier_needed:
            frontier = self._frontier(grid, resolution_m, origin_xy_m, within_window)
            if frontier.any():
                d_fr = distance_transform_edt(~frontier) * resolution_m
                near[on] = d_fr[r, c] <= a.frontier_radius_m
                if a.frontier_radius_m > 0:
                    status[(status == UNKNOWN) & near[on]] = VALID
            if frontier_needed and a.frontier_targets_known:
                near[on] &= known
        near_long = near
        if frontier_needed and a.frontier_min_size_m > 0 and near.any():
            large = long_frontiers(frontier, resolution_m, a.frontier_min_size_m)
            near_long = np.zeros_like(near)
            if large.any():
                d_large = distance_transform_edt(~large)[r, c] * resolution_m
                near_long[on] = near[on] & (d_large <= a.frontier_radius_m)
        out[on] = status
        if within_window:
            out[~self.window.in_area(points[:, 0], points[:, 1])] = OBSTACLE
        return out, near_long, near

    def _frontier(
        self,
        grid: np.ndarray,
        resolution_m: float,
        origin_xy_m: Sequence[float],
        within_window: bool,
    ) -> np.ndarray:
        """bool [H, W]: the frontier cells (of the window's area when within_window)."""
        window = self.window if within_window else None
        return frontier_cells(
            grid, self.cfg.grid.occupied_threshold, resolution_m, origin_xy_m, window
        )
