"""The network input: same-size image channels from an occupancy grid and the robot pose.

Channels (uint8, thesis 3.3.4 (1), figures 3.11-3.13, and 4.4.3):
  0 occupancy: 0 free, 128 unknown, 255 obstacle or padding
  1 frontier:  255 where a free cell borders an unknown one (4-neighbourhood; beyond the grid
               is unknown inside the map area, padding outside it)
  2 pose:      255 on a disc at the robot's position
  3 history:   255 on discs at the previous positions (only with state.history_channel)

The input covers a fixed metric `Window` of the map frame, the same one the action grid covers,
so a pixel and an action point mean the same place in every step. Inside the window, the map
area (the world's extent) reads unknown where the SLAM grid has nothing yet; window beyond the
map area is padding and reads as obstacle (thesis 4.4.4: smaller maps padded as obstacle).
Downsampling keeps the worst cell of each pixel (obstacle > unknown > free, any frontier), so
0.1 m walls survive at the default 0.2 m pixels. Image row 0 is the minimum y, as in the grid;
flip vertically to display.

The default input is 64 x 64 px over 12.8 x 12.8 m (0.2 m/px): the window holds every shipped
world (the largest, hall, is 10.6 x 8.8 m), a 0.65 m door is 3 px wide, the thesis CNN's first
fully connected layer has 64 * 16 * 16 inputs (8.4M weights, trainable on a CPU), and the
default action grid (0.4 m) is exactly every second pixel. Yaw is not drawn: the robot is
holonomic with a 360-degree lidar, so its heading changes nothing it can see (eq. 3.17 sets the
goal yaw from the motion anyway).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from explore.decision.config import AgentConfig

FREE, UNKNOWN, OBSTACLE = 0, 128, 255


@dataclass(frozen=True)
class Window:
    """A rectangle of the map frame: what the network sees and where the action points lie.

    origin_xy_m: lower-left corner [m]. size_xy_m: extent (cfg.state.window_size_m) [m].
    area_xy_m: extent of the explorable map area from the same corner [m]; the rest of the
    window is padding (obstacle). None: the whole window is explorable (deployment).
    """

    origin_xy_m: tuple[float, float]
    size_xy_m: tuple[float, float]
    area_xy_m: tuple[float, float] | None = None

    @classmethod
    def for_map(
        cls, cfg: AgentConfig, origin_xy_m: Sequence[float], area_xy_m: Sequence[float]
    ) -> Window:
        """The thesis case: a map of known extent (e.g. the world's) in the window's corner."""
        return cls(_pair(origin_xy_m), _pair(cfg.state.window_size_m), _pair(area_xy_m))

    @classmethod
    def for_grid(
        cls,
        cfg: AgentConfig,
        shape: tuple[int, int],
        resolution_m: float,
        origin_xy_m: Sequence[float],
    ) -> Window:
        """The grid itself is the map: its extent is the area, anchored at its origin."""
        area = (shape[1] * resolution_m, shape[0] * resolution_m)
        return cls.for_map(cfg, origin_xy_m, area)

    @classmethod
    def centered(cls, cfg: AgentConfig, center_xy_m: Sequence[float]) -> Window:
        """Deployment in an unknown building: the window around a point, all of it explorable."""
        w, h = cfg.state.window_size_m
        return cls((center_xy_m[0] - w / 2, center_xy_m[1] - h / 2), (w, h), None)

    def in_area(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """True where (x, y) lies in the explorable area."""
        aw, ah = self.area_xy_m or self.size_xy_m
        ox, oy = self.origin_xy_m
        return (x >= ox) & (x < ox + aw) & (y >= oy) & (y < oy + ah)


def _pair(v: Sequence[float]) -> tuple[float, float]:
    return (float(v[0]), float(v[1]))


def occupancy_codes(grid: np.ndarray, occupied_threshold: int) -> np.ndarray:
    """uint8 codes of a grid: FREE, UNKNOWN (-1), OBSTACLE (>= occupied_threshold)."""
    codes = np.full(grid.shape, UNKNOWN, np.uint8)
    codes[(grid >= 0) & (grid < occupied_threshold)] = FREE
    codes[grid >= occupied_threshold] = OBSTACLE
    return codes


def frontier_cells(
    grid: np.ndarray,
    occupied_threshold: int,
    resolution_m: float | None = None,
    origin_xy_m: Sequence[float] | None = None,
    window: Window | None = None,
) -> np.ndarray:
    """Free cells with an unknown 4-neighbour.

    Beyond the grid is unknown where it lies in the window's map area (a SLAM grid that has not
    grown there yet) and padding elsewhere; without a window, all of it is unknown.
    """
    unknown = np.pad(grid < 0, 1, constant_values=True)
    if window is not None and resolution_m is not None and origin_xy_m is not None:
        h, w = grid.shape
        xs = origin_xy_m[0] + (np.arange(w + 2) - 0.5) * resolution_m  # padded cell centres
        ys = origin_xy_m[1] + (np.arange(h + 2) - 0.5) * resolution_m
        ring = np.ones((h + 2, w + 2), bool)
        ring[1:-1, 1:-1] = False
        unknown[ring] = window.in_area(xs[None, :], ys[:, None])[ring]
    free = (grid >= 0) & (grid < occupied_threshold)
    near = unknown[:-2, 1:-1] | unknown[2:, 1:-1] | unknown[1:-1, :-2] | unknown[1:-1, 2:]
    return free & near


def long_frontiers(frontier: np.ndarray, resolution_m: float, min_size_m: float) -> np.ndarray:
    """The cells of frontier (bool [H, W]) in 8-connected clusters at least min_size_m long,
    measured as cells x resolution (explore_lite's measure)."""
    labels, n = ndimage.label(frontier, structure=np.ones((3, 3), bool))
    if n == 0:
        return np.zeros_like(frontier)
    keep = np.bincount(labels.ravel()) * resolution_m >= min_size_m
    keep[0] = False  # the background
    return keep[labels]


def _axis_samples(
    n_px: int, px_m: float, k: int, w0: float, g0: float, res: float, n_cells: int
) -> np.ndarray:
    """Grid index (-1 or n_cells when outside) of k sub-samples per pixel along one axis."""
    centres = w0 + (np.arange(n_px * k) + 0.5) * (px_m / k)
    idx = np.floor((centres - g0) / res).astype(np.int64)
    return np.clip(idx, -1, n_cells)


def _resample(
    values: np.ndarray,
    pad_value: int,
    rows: np.ndarray,
    cols: np.ndarray,
    n: int,
    ky: int,
    kx: int,
) -> np.ndarray:
    """Max over each pixel's ky x kx samples of values (padded by one cell of pad_value)."""
    padded = np.pad(values, 1, constant_values=pad_value)
    samples = padded[np.ix_(rows + 1, cols + 1)]
    return samples.reshape(n, ky, n, kx).max(axis=(1, 3))


def _discs(
    xs: np.ndarray, ys: np.ndarray, points: Sequence[Sequence[float]], radius_m: float
) -> np.ndarray:
    """Pixels whose centre lies within radius of a point, plus the pixel holding each point."""
    out = np.zeros((len(ys), len(xs)), bool)
    px, py = xs[1] - xs[0], ys[1] - ys[0]
    for p in points:
        x, y = float(p[0]), float(p[1])
        out |= ((xs[None, :] - x) ** 2 + (ys[:, None] - y) ** 2) <= radius_m**2 + 1e-9
        c = math.floor((x - (xs[0] - px / 2)) / px)
        r = math.floor((y - (ys[0] - py / 2)) / py)
        if 0 <= c < len(xs) and 0 <= r < len(ys):
            out[r, c] = True
    return out


def n_channels(cfg: AgentConfig) -> int:
    return 4 if cfg.state.history_channel else 3


def state_shape(cfg: AgentConfig) -> tuple[int, int, int]:
    n = cfg.state.input_size_px
    return (n_channels(cfg), n, n)


def encode_state(
    grid: np.ndarray,
    resolution_m: float,
    origin_xy_m: Sequence[float],
    pose: Sequence[float],
    history: Sequence[Sequence[float]],
    cfg: AgentConfig,
    window: Window | None = None,
) -> np.ndarray:
    """The state image uint8 [C, n, n] (see the module docstring).

    grid: int8 [H, W], row 0 = min y; -1 unknown, 0 free, 1..100 occupied. resolution_m: cell
    edge [m]. origin_xy_m: map-frame position of cell (0, 0)'s outer corner [m]. pose: robot
    (x, y, yaw) in the map frame [m, m, rad]. history: previous (x, y) positions, oldest first;
    the last cfg.state.history_length are drawn. window: default Window.for_grid (the grid is
    the whole map, padded as obstacle up to the window size).
    """
    if window is None:
        window = Window.for_grid(cfg, grid.shape, resolution_m, origin_xy_m)
    n = cfg.state.input_size_px
    (wx, wy), (ww, wh) = window.origin_xy_m, window.size_xy_m
    px_x, px_y = ww / n, wh / n
    kx = max(1, math.ceil(px_x / resolution_m - 1e-9))
    ky = max(1, math.ceil(px_y / resolution_m - 1e-9))
    gx, gy = float(origin_xy_m[0]), float(origin_xy_m[1])
    cols = _axis_samples(n, px_x, kx, wx, gx, resolution_m, grid.shape[1])
    rows = _axis_samples(n, px_y, ky, wy, gy, resolution_m, grid.shape[0])

    thr = cfg.grid.occupied_threshold
    occupancy = _resample(occupancy_codes(grid, thr), UNKNOWN, rows, cols, n, ky, kx)
    fr = frontier_cells(grid, thr, resolution_m, origin_xy_m, window)
    frontier = _resample(fr.view(np.uint8), 0, rows, cols, n, ky, kx)

    xs = wx + (np.arange(n) + 0.5) * px_x  # pixel centres
    ys = wy + (np.arange(n) + 0.5) * px_y
    padding = ~window.in_area(xs[None, :], ys[:, None])  # at pixel centres
    occupancy[padding] = OBSTACLE
    frontier[padding] = 0

    channels = [occupancy, frontier * 255, _discs(xs, ys, [pose], cfg.state.pose_radius_m) * 255]
    if cfg.state.history_channel:
        recent = list(history)[-cfg.state.history_length :] if cfg.state.history_length else []
        channels.append(_discs(xs, ys, recent, cfg.state.history_radius_m) * 255)
    return np.stack(channels).astype(np.uint8)
