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
    title: str = "",
    scale: int = 4,
) -> None:
    """The final map with the robot's trajectory and its goals, scaled up `scale` times."""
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


def training_curves(run_dir: Path, out: Path, window: int = 100) -> dict[str, list[float]]:
    """Return, rho and loss of a run folder's episodes.jsonl against decisions (thesis figures
    4.13-4.14), with a moving mean over `window` episodes. Returns the binned means per
    `window` episodes: {"episodes", "return", "rho", "loss"}."""
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = (Path(run_dir) / "episodes.jsonl").read_text().splitlines()
    eps = [json.loads(x) for x in lines if x.strip()]
    if not eps:
        raise ValueError(f"{run_dir}: no episodes yet")
    x = np.array([e["decisions"] for e in eps], float)
    series = {
        "return": np.array([e["return"] for e in eps], float),
        "rho": np.array([e["rho"] if e["rho"] is not None else np.nan for e in eps], float),
        "loss": np.array([e["loss"] if e["loss"] is not None else np.nan for e in eps], float),
    }
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.5))
    for ax, (name, y) in zip(axes, series.items(), strict=True):
        ax.plot(x, y, ".", ms=2, alpha=0.3)
        k = min(window, len(y))
        kernel = np.ones(k) / k
        finite = np.where(np.isfinite(y), y, np.nanmean(y) if np.isfinite(y).any() else 0.0)
        ax.plot(x[k - 1 :], np.convolve(finite, kernel, mode="valid"), lw=2)
        ax.set_xlabel("decisions")
        ax.set_title(f"{name} (mean of {k} episodes)")
    fig.suptitle(f"{Path(run_dir).name}: {len(eps)} episodes, {int(x[-1])} decisions")
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    bins: dict[str, list[float]] = {"episodes": [], "return": [], "rho": [], "loss": []}
    for start in range(0, len(eps), window):
        bins["episodes"].append(min(start + window, len(eps)))
        for name, y in series.items():
            chunk = y[start : start + window]
            bins[name].append(float(np.nanmean(chunk)) if np.isfinite(chunk).any() else None)
    return bins


def render_world(world_yaml: Path, out: Path, scale: int = 2) -> None:
    """A world's ground truth with its start poses (green circles)."""
    from explore import _core

    w = _core.load_world(str(world_yaml))
    m = w.map
    h = m.height
    img = Image.fromarray(np.flipud(map_gray(m.cells))).convert("RGB")
    img = img.resize((m.width * scale, h * scale), Image.NEAREST)
    draw = ImageDraw.Draw(img)
    for p in w.start_poses:
        x = (p.x - m.origin_x_m) / m.resolution_m * scale
        y = (h - (p.y - m.origin_y_m) / m.resolution_m) * scale
        draw.ellipse([x - 6, y - 6, x + 6, y + 6], outline=(0, 160, 0), width=2)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    img.save(out)
