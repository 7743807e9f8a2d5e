"""Pictures of maps and episodes (PNG), north up.

Colours follow map_server and rviz: free white, occupied black (darker = more likely), unknown
grey. Episodes add the trajectory (blue, start green), and the goals coloured by their target
class as in thesis figure 3.7: valid green, in unknown space orange, in an obstacle red.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

TARGET_COLOURS = {"valid": (0, 170, 0), "unknown": (255, 140, 0), "obstacle": (220, 0, 0)}


def map_gray(cells: np.ndarray) -> np.ndarray:
    """uint8 [H, W] grey image of an occupancy grid, row 0 = min y (not yet flipped)."""
    cells = np.asarray(cells)
    img = np.full(cells.shape, 205, dtype=np.uint8)
    known = cells >= 0
    img[known] = (255 - cells[known].astype(np.int32) * 255 // 100).astype(np.uint8)
    return img


def save_map_png(cells: np.ndarray, path: Path) -> None:
    """Occupancy grid as a grey PNG, north up."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.flipud(map_gray(cells))).save(path)


def render_episode(
    path: Path,
    view,  # explore.exploration.MapView
    trajectory: Sequence[Sequence[float]],
    goals: Sequence[tuple[float, float, str]],
    occupied_threshold: int = 50,
    title: str = "",
    scale: int = 4,
) -> None:
    """The final map with the robot's trajectory and its goals, scaled up `scale` times."""
    del occupied_threshold  # the grey levels show occupancy directly
    h, w = view.grid.shape
    rgb = np.repeat(np.flipud(map_gray(view.grid))[:, :, None], 3, axis=2)
    img = Image.fromarray(rgb).resize((w * scale, h * scale), Image.NEAREST)
    draw = ImageDraw.Draw(img)
    res, (ox, oy) = view.resolution_m, view.origin_xy_m

    def px(p: Sequence[float]) -> tuple[float, float]:
        return ((p[0] - ox) / res * scale, (h - (p[1] - oy) / res) * scale)

    if len(trajectory) > 1:
        draw.line([px(p) for p in trajectory], fill=(30, 90, 255), width=2)
    if trajectory:
        x, y = px(trajectory[0])
        draw.ellipse([x - 5, y - 5, x + 5, y + 5], outline=(0, 120, 0), width=2)
    for gx, gy, target in goals:
        x, y = px((gx, gy))
        draw.ellipse([x - 3, y - 3, x + 3, y + 3], fill=TARGET_COLOURS.get(target, (0, 0, 0)))
    if title:
        draw.text((4, 4), title, fill=(0, 0, 0))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    img.save(path)
