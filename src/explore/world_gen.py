"""Procedural buildings for training diversity (issue 9): rooms, corridors, doors, open halls
and dead ends, drawn from a seed.

    image, origin, start = generate(GenOptions(seed=7))
    rosrun explore gen_worlds --seeds 0:100 --out worlds/generated/train

The building is split recursively (binary space partitioning) along its longer side until the
parts are room-sized. A split becomes a wall with a door (sometimes two: loops), a corridor (two
walls a corridor width apart, each with a door), or nothing (the two rooms are one open hall).
Some rooms get a wall stub from one side: a blind alcove, a dead end. Doors sit clear of the
walls that meet their wall, and the free space, shrunk by the robot's clearance, is checked to be
one connected region; a draw that fails is redrawn from the next sub-seed, so a seed always
gives the same building.

Seeds: by convention 0-9999 are for training and 10000 and above are held out for testing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from explore.world_io import FREE_PIXEL, OCCUPIED_PIXEL, UNKNOWN_PIXEL

TRAIN_SEEDS = range(0, 10_000)
TEST_SEEDS = range(10_000, 20_000)


@dataclass
class GenOptions:
    width_m: float = 12.0  # outer size of the building along x [m]
    height_m: float = 9.0  # ... along y [m]
    resolution_m: float = 0.05  # cell size of the image [m]
    min_room_m: float = 1.8  # no room side shorter than this [m]
    max_room_m: float = 5.0  # parts larger than this are split again [m]
    wall_thickness_m: float = 0.1  # [m]
    door_min_m: float = 0.7  # door width range [m]
    door_max_m: float = 1.1
    corridor_prob: float = 0.25  # a split becomes a corridor [0-1]
    corridor_width_m: float = 1.0  # [m]
    hall_prob: float = 0.15  # a split is left open: one hall [0-1]
    extra_door_prob: float = 0.2  # a second door in a wall (loops) [0-1]
    dead_end_prob: float = 0.3  # a room gets a wall stub (an alcove) [0-1]
    clearance_m: float = 0.2  # free space shrunk by this must stay connected (robot hull) [m]
    seed: int = 0

    def __post_init__(self) -> None:
        if self.min_room_m * 2 > self.max_room_m:
            raise ValueError("max_room_m must be at least twice min_room_m")
        if not 0 < self.door_min_m <= self.door_max_m < self.min_room_m:
            raise ValueError("door widths must satisfy 0 < door_min_m <= door_max_m < min_room_m")
        if self.width_m < self.min_room_m or self.height_m < self.min_room_m:
            raise ValueError("the building is smaller than one room")


class _Drawing:
    """Walls as boxes on a cell grid (row 0 = min y), doors as openings carved last."""

    def __init__(self, o: GenOptions, rng: np.random.Generator) -> None:
        self.o, self.rng = o, rng
        self.res = o.resolution_m
        n_x, n_y = (int(round(v / self.res)) for v in (o.width_m, o.height_m))
        self.wall = np.zeros((n_y, n_x), bool)
        self.doors: list[tuple[slice, slice]] = []
        self.t = max(1, int(round(o.wall_thickness_m / self.res)))

    def cells(self, v_m: float) -> int:
        return int(round(v_m / self.res))

    def wall_x(self, x_m: float, y0_m: float, y1_m: float, doors: int) -> None:
        """A wall along y at x_m from y0_m to y1_m with doors."""
        c, r0, r1 = self.cells(x_m), self.cells(y0_m), self.cells(y1_m)
        self.wall[r0:r1, c : c + self.t] = True
        for lo, hi in self._door_spans(y0_m, y1_m, doors):
            self.doors.append((slice(lo, hi), slice(c - 1, c + self.t + 1)))

    def wall_y(self, y_m: float, x0_m: float, x1_m: float, doors: int) -> None:
        r, c0, c1 = self.cells(y_m), self.cells(x0_m), self.cells(x1_m)
        self.wall[r : r + self.t, c0:c1] = True
        for lo, hi in self._door_spans(x0_m, x1_m, doors):
            self.doors.append((slice(r - 1, r + self.t + 1), slice(lo, hi)))

    def _door_spans(self, a_m: float, b_m: float, doors: int) -> list[tuple[int, int]]:
        """Door openings (cells) along [a_m, b_m], clear of its ends by a wall thickness and
        the clearance, so a wall that meets this one there cannot close them."""
        o = self.o
        margin = o.wall_thickness_m + o.clearance_m + 0.05
        out = []
        for _ in range(doors):
            width = self.rng.uniform(o.door_min_m, o.door_max_m)
            lo_m, hi_m = a_m + margin, b_m - margin - width
            if hi_m <= lo_m:
                continue
            start = self.rng.uniform(lo_m, hi_m)
            out.append((self.cells(start), self.cells(start + width)))
        return out


def _split(d: _Drawing, x0: float, y0: float, x1: float, y1: float) -> None:
    """Recursive partition of the rectangle [x0, x1] x [y0, y1] (metres, inside walls)."""
    o, rng = d.o, d.rng
    w, h = x1 - x0, y1 - y0
    along_x = w >= h  # split the longer side
    side = w if along_x else h
    if side < 2 * o.min_room_m or (side <= o.max_room_m and rng.random() < 0.5):
        if rng.random() < o.dead_end_prob:
            _stub(d, x0, y0, x1, y1)
        return
    t = o.wall_thickness_m
    corridor_gap = o.corridor_width_m + t
    corridor = rng.random() < o.corridor_prob and side >= 2 * o.min_room_m + corridor_gap + t
    gap = corridor_gap if corridor else 0.0
    # Both parts keep at least min_room_m beside the wall(s) of the split.
    lo = (x0 if along_x else y0) + o.min_room_m
    hi = (x0 if along_x else y0) + side - o.min_room_m - gap - t
    if hi <= lo:
        return
    cut = rng.uniform(lo, hi)
    open_hall = not corridor and rng.random() < o.hall_prob
    doors = 1 + int(rng.random() < o.extra_door_prob)
    cuts = [cut, cut + gap] if corridor else [cut]
    if not open_hall:
        for c in cuts:
            if along_x:
                d.wall_x(c, y0, y1, doors)
            else:
                d.wall_y(c, x0, x1, doors)
    if along_x:
        _split(d, x0, y0, cut, y1)
        _split(d, cuts[-1] + t, y0, x1, y1)
    else:
        _split(d, x0, y0, x1, cut)
        _split(d, x0, cuts[-1] + t, x1, y1)


def _stub(d: _Drawing, x0: float, y0: float, x1: float, y1: float) -> None:
    """A wall from the middle of one side of the room, 40-60% across: an alcove."""
    rng = d.rng
    frac = rng.uniform(0.4, 0.6)
    if x1 - x0 >= y1 - y0:  # a stub along y from the bottom or top wall
        x = rng.uniform(x0 + 0.3 * (x1 - x0), x0 + 0.7 * (x1 - x0))
        length = frac * (y1 - y0)
        lo, hi = (y0, y0 + length) if rng.random() < 0.5 else (y1 - length, y1)
        d.wall_x(x, lo, hi, 0)
    else:
        y = rng.uniform(y0 + 0.3 * (y1 - y0), y0 + 0.7 * (y1 - y0))
        length = frac * (x1 - x0)
        lo, hi = (x0, x0 + length) if rng.random() < 0.5 else (x1 - length, x1)
        d.wall_y(y, lo, hi, 0)


def _draw(o: GenOptions, rng: np.random.Generator) -> np.ndarray:
    """bool [H, W] walls of one draw (row 0 = min y), outer walls included."""
    d = _Drawing(o, rng)
    t = o.wall_thickness_m
    _split(d, t, t, o.width_m - t, o.height_m - t)
    for sl in d.doors:
        d.wall[sl] = False
    d.wall[: d.t, :] = d.wall[-d.t :, :] = True
    d.wall[:, : d.t] = d.wall[:, -d.t :] = True
    return d.wall


def _connected(walls: np.ndarray, o: GenOptions) -> bool:
    """Whether the free space the robot's centre can reach (walls grown by the clearance) is
    one region covering nearly all of the building's free cells."""
    r = max(1, int(np.ceil(o.clearance_m / o.resolution_m)))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    grown = ndimage.binary_dilation(walls, structure=xx**2 + yy**2 <= r * r)
    labels, n = ndimage.label(~grown)
    if n == 0:
        return False
    sizes = np.bincount(labels.ravel())[1:]
    return bool(sizes.max() >= 0.98 * sizes.sum())


def generate(o: GenOptions) -> tuple[np.ndarray, tuple[float, float], tuple[float, float, float]]:
    """A building: the map_server image (uint8, row 0 = max y), the origin (x, y) [m] of its
    lower-left corner and a start pose (x, y, yaw) in free space clear of walls."""
    for attempt in range(100):
        rng = np.random.default_rng([o.seed, attempt])
        walls = _draw(o, rng)
        if _connected(walls, o):
            break
    else:
        raise RuntimeError(f"world_gen: no connected building in 100 draws for seed {o.seed}")
    # A one-cell unknown border outside the outer walls, as the shipped worlds have.
    image = np.where(walls, OCCUPIED_PIXEL, FREE_PIXEL).astype(np.uint8)
    image = np.pad(image, 1, constant_values=UNKNOWN_PIXEL)
    clear = ndimage.distance_transform_edt(image != OCCUPIED_PIXEL) * o.resolution_m
    clear[image == UNKNOWN_PIXEL] = 0.0
    rows, cols = np.nonzero(clear >= max(0.5, 2 * o.clearance_m))
    k = int(rng.integers(len(rows)))
    origin = (-o.resolution_m, -o.resolution_m)
    start = (
        origin[0] + (cols[k] + 0.5) * o.resolution_m,
        origin[1] + (rows[k] + 0.5) * o.resolution_m,
        float(rng.uniform(-np.pi, np.pi)),
    )
    return np.flipud(image).copy(), origin, start
