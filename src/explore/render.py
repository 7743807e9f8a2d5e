"""Pictures of maps and episodes (PNG), north up.

Colours follow map_server and rviz: free white, occupied black (darker = more likely), unknown
grey. Episodes add the trajectory (blue, start green), and the goals coloured by their target
class as in thesis figure 3.7: valid green, in unknown space orange, in an obstacle red.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from explore.exploration import MapView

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


FRONTIER_COLOUR = (200, 0, 200)


@dataclass
class Frame:
    """What one picture of an episode shows: the map, the path so far, the goals sent, and
    optionally the action points (classes as in figure 3.7) with their Q-values."""

    view: MapView
    trajectory: list[tuple[float, float]]
    goals: list[tuple[float, float, str]]
    title: str = ""
    frontier: np.ndarray | None = None  # bool [H, W] like view.grid
    action_points: np.ndarray | None = None  # [n, 2] map frame [m]
    action_classes: np.ndarray | None = None  # [n] VALID / UNKNOWN / OBSTACLE
    action_spacing_m: float = 0.0
    q_values: np.ndarray | None = None  # [n]


def episode_frame(episode, title: str = "", q_values: np.ndarray | None = None) -> Frame:
    """A Frame of an explore.exploration.Episode as it stands (its current map)."""
    from explore.decision.state import frontier_cells

    m = episode.obs.map
    thr = episode.cfg.grid.occupied_threshold
    return Frame(
        view=MapView(m.grid.copy(), m.resolution_m, tuple(m.origin_xy_m)),
        trajectory=list(episode.trajectory),
        goals=list(episode.goals),
        title=title,
        frontier=frontier_cells(m.grid, thr),
        action_points=episode.actions.points,
        action_classes=episode.actions.classify(m.grid, m.resolution_m, m.origin_xy_m),
        action_spacing_m=episode.actions.spacing_m,
        q_values=q_values,
    )


def _padded(grid: np.ndarray, view: MapView, extent: MapView, fill: int | bool) -> np.ndarray:
    """A grid laid out like view placed into extent's larger grid (same resolution)."""
    out = np.full(extent.grid.shape, fill, grid.dtype)
    c0 = int(round((view.origin_xy_m[0] - extent.origin_xy_m[0]) / view.resolution_m))
    r0 = int(round((view.origin_xy_m[1] - extent.origin_xy_m[1]) / view.resolution_m))
    h, w = grid.shape
    out[r0 : r0 + h, c0 : c0 + w] = grid
    return out


def _viridis(t: np.ndarray) -> np.ndarray:
    """uint8 [n, 3] colours of t in [0, 1] on matplotlib's viridis."""
    from matplotlib import colormaps

    return (colormaps["viridis"](np.clip(t, 0.0, 1.0))[:, :3] * 255).astype(np.uint8)


def frame_image(frame: Frame, scale: int = 4, extent: MapView | None = None) -> Image.Image:
    """A Frame drawn north up, `scale` pixels per cell, on extent's area if given (GIF frames
    share one canvas while the SLAM grid grows)."""
    view, frontier = frame.view, frame.frontier
    if extent is not None:
        if frontier is not None:
            frontier = _padded(frontier, view, extent, False)
        view = MapView(_padded(view.grid, view, extent, -1), view.resolution_m, extent.origin_xy_m)
    h, w = view.grid.shape
    rgb = np.repeat(map_gray(view.grid)[:, :, None], 3, axis=2)
    if frontier is not None:
        rgb[frontier] = FRONTIER_COLOUR
    img = Image.fromarray(np.flipud(rgb)).resize((w * scale, h * scale), Image.NEAREST)
    res, (ox, oy) = view.resolution_m, view.origin_xy_m

    def px(p: Sequence[float]) -> tuple[float, float]:
        return ((p[0] - ox) / res * scale, (h - (p[1] - oy) / res) * scale)

    if frame.q_values is not None and frame.action_points is not None:
        # Q heatmap: one translucent square per action, scaled to the frame's own range.
        q = np.asarray(frame.q_values, np.float64)
        lo, hi = float(q.min()), float(q.max())
        colours = _viridis((q - lo) / (hi - lo) if hi > lo else np.zeros_like(q))
        overlay = Image.new("RGBA", img.size, (0, 0, 0, 0))
        od = ImageDraw.Draw(overlay)
        half = frame.action_spacing_m / 2
        for (x, y), c in zip(frame.action_points, colours, strict=True):
            (x0, y1), (x1, y0) = px((x - half, y - half)), px((x + half, y + half))
            od.rectangle([x0, y0, x1, y1], fill=(*map(int, c), 130))
        img = Image.alpha_composite(img.convert("RGBA"), overlay).convert("RGB")
    draw = ImageDraw.Draw(img)
    if frame.action_points is not None and frame.action_classes is not None:
        for (x, y), k in zip(frame.action_points, frame.action_classes, strict=True):
            cx, cy = px((x, y))
            colour = TARGET_COLOURS[("valid", "unknown", "obstacle")[int(k)]]
            draw.rectangle([cx - 1, cy - 1, cx + 1, cy + 1], fill=colour)
    if len(frame.trajectory) > 1:
        draw.line([px(p) for p in frame.trajectory], fill=(30, 90, 255), width=2)
    if frame.trajectory:
        x, y = px(frame.trajectory[0])
        draw.ellipse([x - 5, y - 5, x + 5, y + 5], outline=(0, 120, 0), width=2)
    for gx, gy, target in frame.goals:
        x, y = px((gx, gy))
        draw.ellipse([x - 4, y - 4, x + 4, y + 4], fill=TARGET_COLOURS.get(target, (0, 0, 0)))
    if frame.title:
        draw.text((4, 4), frame.title, fill=(0, 0, 0))
    return img


def save_gif(frames: Sequence[Frame], path: Path, frame_ms: int = 700, scale: int = 3) -> None:
    """An animated GIF of an episode's frames on one canvas (the union of their maps)."""
    if not frames:
        raise ValueError("no frames to animate")
    res = frames[0].view.resolution_m
    lo = np.min([f.view.origin_xy_m for f in frames], axis=0)
    hi = np.max(
        [np.add(f.view.origin_xy_m, np.array(f.view.grid.shape[::-1]) * res) for f in frames],
        axis=0,
    )
    shape = tuple(int(round(v)) for v in ((hi - lo) / res)[::-1])
    extent = MapView(np.empty(shape, np.int8), res, (float(lo[0]), float(lo[1])))
    images = [frame_image(f, scale, extent) for f in frames]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    # The last frame stays up longer, so the result can be read before the loop restarts.
    durations = [frame_ms] * (len(images) - 1) + [frame_ms * 4]
    images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0)


def render_episode(
    path: Path,
    view: MapView,
    trajectory: Sequence[Sequence[float]],
    goals: Sequence[tuple[float, float, str]],
    title: str = "",
    scale: int = 4,
) -> None:
    """The final map with the robot's trajectory and its goals, scaled up `scale` times."""
    frame = Frame(view, [tuple(p) for p in trajectory], list(goals), title)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    frame_image(frame, scale).save(path)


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


def search_curves(model_path: Path, out: Path) -> list[dict[str, float]]:
    """The learning curve of a policy_search model file (models/utility_frontier.json): per
    generation the objective (total path on its training maps, an unfinished episode counted
    as the whole path budget) of the best candidate, of the mean (the first candidate) and the
    population's median, against generation 0's mean (the weights it started from); and the
    mean weights, times the search's feature scales so they share one axis. Returns the rows."""
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from explore.tools.policy_search import FEATURE_SCALES

    keys = ("best_objective_m", "mean_objective_m", "population_median_m")
    try:
        model = json.loads(Path(model_path).read_text())
        history, features = model["search"]["history"], list(model["features"])
        objectives = {k: [float(h[k]) for h in history] for k in keys}
        weights = np.array([h["mean_weights"] for h in history], float)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{model_path}: not a policy_search model ({e})") from e
    if not history:
        raise ValueError(f"{model_path}: no generation searched yet")
    if weights.shape[1] != len(features) or len(features) != len(FEATURE_SCALES):
        raise ValueError(
            f"{model_path}: {len(features)} features, this search has {len(FEATURE_SCALES)}"
        )
    gens = np.arange(len(history))
    fig, (ax, aw) = plt.subplots(1, 2, figsize=(13, 4))
    for key, label in zip(keys, ("best candidate", "mean", "population median"), strict=True):
        ax.plot(gens, objectives[key], "o-", ms=3, label=label)
    ax.axhline(objectives["mean_objective_m"][0], color="gray", ls="--", label="start weights")
    ax.set_xlabel("generation")
    ax.set_ylabel("objective: total path [m]")
    ax.legend()
    ax.set_title("objective on the training maps")
    weights = weights * np.asarray(FEATURE_SCALES)
    for k, name in enumerate(features):
        aw.plot(gens, weights[:, k], "o-", ms=3, label=name)
    aw.set_xlabel("generation")
    aw.set_title("mean weight x feature scale")
    aw.legend(fontsize=7, ncol=2)
    fig.suptitle(f"{Path(model_path).name}: {len(history)} generations")
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return [{k: objectives[k][g] for k in keys} for g in range(len(history))]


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
