"""render: frames of an episode (frontiers, action classes, Q heatmap) with exact pixels on a
synthetic map, GIF frames on one canvas while the map grows, and `render episode` on the real
core backend."""

import numpy as np
from PIL import Image

from explore import render
from explore.decision.actions import OBSTACLE, UNKNOWN, VALID
from explore.exploration import MapView
from explore.tools import render_tool


def _frame(**kw) -> render.Frame:
    grid = np.full((10, 20), -1, np.int8)
    grid[:, :10] = 0  # free left half, unknown right half
    frontier = np.zeros(grid.shape, bool)
    frontier[:, 9] = True
    return render.Frame(MapView(grid, 0.1, (0.0, 0.0)), [], [], frontier=frontier, **kw)


def test_frame_pixels_follow_the_legend() -> None:
    img = np.asarray(render.frame_image(_frame(), scale=1))
    assert img.shape == (10, 20, 3)
    assert tuple(img[5, 2]) == (255, 255, 255)  # free
    assert tuple(img[5, 15]) == (205, 205, 205)  # unknown
    assert tuple(img[5, 9]) == render.FRONTIER_COLOUR


def test_action_points_and_q_heatmap() -> None:
    points = np.array([[0.25, 0.55], [1.25, 0.55], [1.75, 0.55]])
    classes = np.array([VALID, UNKNOWN, OBSTACLE])
    f = _frame(action_points=points, action_classes=classes, action_spacing_m=0.4)
    img = np.asarray(render.frame_image(f, scale=10))
    for (x, y), name in zip(points, ("valid", "unknown", "obstacle"), strict=True):
        row, col = int(round((1.0 - y) * 100)), int(round(x * 100))
        assert tuple(img[row, col]) == render.TARGET_COLOURS[name]
    q = render.frame_image(
        _frame(action_points=points, action_spacing_m=0.4, q_values=np.array([0.0, 1.0, 0.5])),
        scale=10,
    )
    q = np.asarray(q).astype(int)
    low, high = q[45, 15], q[45, 115]  # beside the points, inside their squares
    # viridis: the lowest Q is dark violet (blue > green), the highest yellow (red, green high).
    assert low[2] > low[1] and high[0] > 200 and high[1] > 200


def test_gif_frames_share_the_grown_canvas(tmp_path) -> None:
    small = render.Frame(MapView(np.zeros((5, 5), np.int8), 0.1, (0.5, 0.5)), [], [])
    big = render.Frame(MapView(np.zeros((10, 20), np.int8), 0.1, (0.0, 0.0)), [], [])
    out = tmp_path / "a.gif"
    render.save_gif([small, big], out, scale=2)
    gif = Image.open(out)
    assert gif.n_frames == 2 and gif.size == (40, 20)
    first = np.asarray(gif.convert("RGB"))
    # The small map sits at its own place on the canvas: cells (5..9, 5..9), the rest unknown.
    assert tuple(first[20 - 2 * 7, 2 * 7]) == (255, 255, 255)
    assert tuple(first[20 - 2 * 2, 2 * 2]) == (205, 205, 205)


def test_render_episode_on_the_core_backend(tmp_path, capsys) -> None:
    gif, png = tmp_path / "ep.gif", tmp_path / "final.png"
    rc = render_tool.main(
        [
            "episode",
            "simple",
            "--policy",
            "frontier",
            "--seed",
            "1",
            "--gif",
            str(gif),
            "--png",
            str(png),
            "--step_limit",
            "4",
        ]
    )
    assert rc == 0
    decisions = int(capsys.readouterr().out.split(" decisions")[0].split()[-1])
    assert 1 <= decisions <= 4
    assert Image.open(gif).n_frames == decisions + 1  # one per decision and the final map
    assert Image.open(png).size[0] > 100


def test_render_episode_refuses_a_qmap_without_an_agent(tmp_path, capsys) -> None:
    rc = render_tool.main(["episode", "simple", "--qmap", str(tmp_path / "q.png")])
    assert rc == 2 and "--qmap needs --policy d3qn" in capsys.readouterr().err
