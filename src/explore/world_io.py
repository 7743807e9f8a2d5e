"""Writing and drawing worlds in the map_server format of worlds/README.md.

Loading and validation live in the C++ core (`explore._core.load_world`) so the simulator node,
the bindings and every tool refuse a malformed world the same way; this module only writes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from PIL import Image
from scipy import ndimage

# map_server trinary pixel values written by our tools (negate: 0).
FREE_PIXEL = 254
OCCUPIED_PIXEL = 0
UNKNOWN_PIXEL = 205


@dataclass
class Wall:
    """A straight wall: a box centred at (x_m, y_m), length_m along its yaw, thickness_m across."""

    x_m: float
    y_m: float
    length_m: float
    thickness_m: float = 0.15
    yaw_rad: float = 0.0


@dataclass
class WorldSpec:
    """Everything needed to draw a world from walls."""

    name: str
    walls: list[Wall]
    resolution_m: float = 0.025
    margin_m: float = 0.2
    start_poses: list[tuple[float, float, float]] = field(default_factory=list)
    completion_ratio: float = 0.95
    step_limit: int = 0
    description: str = ""


def rasterize_walls(spec: WorldSpec) -> tuple[np.ndarray, tuple[float, float]]:
    """Occupancy image (row 0 = max y; map_server trinary pixels) and the world origin (x, y) in m.

    A cell is occupied when its centre lies inside any wall box; the image covers the walls'
    bounding box plus margin_m; free cells connected to the image border (outside the outer
    walls) are unknown.
    """
    corners = []
    for w in spec.walls:
        c, s = math.cos(w.yaw_rad), math.sin(w.yaw_rad)
        for u in (-0.5 * w.length_m, 0.5 * w.length_m):
            for v in (-0.5 * w.thickness_m, 0.5 * w.thickness_m):
                corners.append((w.x_m + c * u - s * v, w.y_m + s * u + c * v))
    pts = np.array(corners)
    lo = pts.min(axis=0) - spec.margin_m
    hi = pts.max(axis=0) + spec.margin_m
    res = spec.resolution_m
    width, height = (np.ceil((hi - lo) / res)).astype(int)
    xs = lo[0] + (np.arange(width) + 0.5) * res
    ys = lo[1] + (np.arange(height) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys)  # row 0 = min y
    occupied = np.zeros(gx.shape, dtype=bool)
    for w in spec.walls:
        c, s = math.cos(w.yaw_rad), math.sin(w.yaw_rad)
        dx, dy = gx - w.x_m, gy - w.y_m
        u, v = c * dx + s * dy, -s * dx + c * dy
        occupied |= (np.abs(u) <= 0.5 * w.length_m) & (np.abs(v) <= 0.5 * w.thickness_m)
    image = np.where(occupied, OCCUPIED_PIXEL, FREE_PIXEL).astype(np.uint8)
    # Free space reachable from the image border lies outside the building: mark it unknown so
    # that ground-truth free space (the exploration rate's denominator) is the interior only.
    labels, _ = ndimage.label(~occupied)
    outside = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    image[np.isin(labels, outside[outside > 0])] = UNKNOWN_PIXEL
    return image[::-1].copy(), (float(lo[0]), float(lo[1]))


def write_world(
    out_dir: Path,
    name: str,
    image: np.ndarray,
    resolution_m: float,
    origin_xy_m: tuple[float, float],
    start_poses: list[tuple[float, float, float]] | None = None,
    start_region: tuple[tuple[float, float], tuple[float, float]] | None = None,
    completion_ratio: float = 0.95,
    step_limit: int = 0,
    comment: str = "",
) -> Path:
    """Writes NAME.png and NAME.yaml (map_server keys plus the `explore:` block) into out_dir.

    image: uint8, row 0 = max y, map_server trinary values (FREE_PIXEL / OCCUPIED_PIXEL /
    UNKNOWN_PIXEL). Returns the YAML path.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image, mode="L").save(out_dir / f"{name}.png", optimize=True)
    doc: dict = {
        "image": f"{name}.png",
        "resolution": float(resolution_m),
        "origin": [round(float(origin_xy_m[0]), 6), round(float(origin_xy_m[1]), 6), 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    ex: dict = {"completion_ratio": float(completion_ratio)}
    if start_poses:
        ex["start_poses"] = [[round(float(v), 4) for v in p] for p in start_poses]
    if start_region:
        ex["start_region"] = {"min": list(start_region[0]), "max": list(start_region[1])}
    if step_limit:
        ex["step_limit"] = int(step_limit)
    doc["explore"] = ex
    yaml_path = out_dir / f"{name}.yaml"
    header = "".join(f"# {line}\n" for line in comment.splitlines()) if comment else ""
    yaml_path.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return yaml_path


def write_wall_world(spec: WorldSpec, out_dir: Path) -> Path:
    """Rasterizes spec and writes it as a world; returns the YAML path."""
    image, origin = rasterize_walls(spec)
    return write_world(
        out_dir,
        spec.name,
        image,
        spec.resolution_m,
        origin,
        start_poses=spec.start_poses,
        completion_ratio=spec.completion_ratio,
        step_limit=spec.step_limit,
        comment=spec.description,
    )
