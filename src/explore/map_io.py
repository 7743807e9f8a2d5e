"""Maps on disk in map_server's format (map_saver's trinary PGM and its YAML), with a PNG.

    save_map(view, Path("runs/robot/map"))  ->  map.pgm, map.yaml, map.png

Cells: free (< free_thresh) 254, occupied (> occupied_thresh) 0, unknown 205, as map_saver
writes them; the YAML's origin is the map-frame pose of the lower-left pixel. Files are written
to temporary names and renamed, so a process killed mid-write leaves the previous map whole.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image

from explore.exploration import MapView

OCCUPIED_THRESH = 0.65  # map_server defaults
FREE_THRESH = 0.196


def map_image(grid: np.ndarray) -> np.ndarray:
    """uint8 [H, W] trinary image of an occupancy grid, north up (row 0 = max y)."""
    img = np.full(grid.shape, 205, np.uint8)
    known = grid >= 0
    p = np.where(known, grid, 0) / 100.0
    img[known & (p < FREE_THRESH)] = 254
    img[known & (p > OCCUPIED_THRESH)] = 0
    return np.flipud(img)


def _replace(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def save_map(view: MapView, stem: Path) -> list[Path]:
    """stem.pgm + stem.yaml (map_server) and stem.png; returns the three paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    img = Image.fromarray(map_image(view.grid))
    pgm, yaml_path, png = (stem.with_suffix(s) for s in (".pgm", ".yaml", ".png"))
    _replace(pgm, lambda p: img.save(p, format="PPM"))
    _replace(png, lambda p: img.save(p, format="PNG"))
    x, y = view.origin_xy_m
    text = (
        f"image: {pgm.name}\n"
        f"resolution: {view.resolution_m:.6f}\n"
        f"origin: [{x:.6f}, {y:.6f}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\n"
        f"free_thresh: {FREE_THRESH}\n"
    )
    _replace(yaml_path, lambda p: p.write_text(text))
    return [pgm, yaml_path, png]


def load_map(yaml_path: Path) -> MapView:
    """A map_server map back as a MapView (occupied 100, free 0, unknown -1)."""
    import yaml

    meta = yaml.safe_load(Path(yaml_path).read_text())
    img = np.asarray(Image.open(Path(yaml_path).parent / meta["image"]).convert("L"), np.float64)
    p = (255.0 - img) / 255.0 if not meta.get("negate", 0) else img / 255.0
    grid = np.full(img.shape, -1, np.int8)
    grid[p > meta["occupied_thresh"]] = 100
    grid[p < meta["free_thresh"]] = 0
    return MapView(np.flipud(grid).copy(), float(meta["resolution"]), tuple(meta["origin"][:2]))
