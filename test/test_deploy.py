"""Deploy mode without ground truth: completion from the map alone (explore.deploy), the map in
map_server format (explore.map_io), and a deployed Run that saves the map every decision,
numbers on after a restart and drives back to its start."""

import numpy as np
import pytest
from test_training import ScriptedBackend, small_cfg

from explore.deploy import CompletionOptions, MapCompletion
from explore.exploration import Episode, MapView
from explore.map_io import load_map, map_image, save_map
from explore.policies import FrontierPolicy, find_frontiers
from explore.training import Run, RunOptions


class RobotBackend(ScriptedBackend):
    """The scripted room as a robot sees it: no ground truth, no completion ratio."""

    world_name = "robot"

    def truth_free_area_m2(self) -> None:
        return None

    def completion_ratio(self) -> None:
        return None


def deploy_cfg():
    cfg = small_cfg()
    cfg.episode.step_limit = 50
    return cfg


def test_map_server_files_round_trip(tmp_path) -> None:
    grid = np.full((4, 6), -1, np.int8)
    grid[0, :] = 100  # the bottom row (min y) is a wall
    grid[1:3, 1:5] = 0
    grid[3, 5] = 50  # between the thresholds: unknown, as map_saver writes it
    view = MapView(grid, 0.05, (-1.0, 2.5))
    pgm, yaml_path, png = save_map(view, tmp_path / "map")
    img = map_image(grid)
    assert img[-1, 0] == 0 and img[-2, 1] == 254 and img[0, 5] == 205  # north up
    assert yaml_path.read_text().splitlines()[:3] == [
        "image: map.pgm",
        "resolution: 0.050000",
        "origin: [-1.000000, 2.500000, 0.0]",
    ]
    back = load_map(yaml_path)
    expected = np.where(grid == 50, -1, grid)
    np.testing.assert_array_equal(back.grid, expected)
    assert back.origin_xy_m == (-1.0, 2.5) and png.exists() and pgm.read_bytes()[:2] == b"P5"


def test_completion_by_frontiers_failures_and_stalling() -> None:
    ep = Episode(deploy_cfg(), RobotBackend())
    ep.start()
    done = MapCompletion(CompletionOptions(stall_decisions=2, stall_gain_m2=0.1))
    assert done.update(ep) is None  # a fresh map: frontiers all around
    # Navigation failed next to every frontier, once: that may be passing; twice: unreachable.
    blocked = MapCompletion()
    for attempt in range(2):
        for f in find_frontiers(ep):
            info = {"target": "valid", "nav": "failed", "goal": (*f.goal_xy, 0.0)}
            reason = blocked.update(ep, info)
        assert reason == (None if attempt == 0 else "no_frontier")
    # The known area does not grow for 2 decisions: stalled.
    assert done.update(ep, {"target": "obstacle", "nav": "succeeded"}) is None
    assert done.update(ep, {"target": "obstacle", "nav": "succeeded"}) == "stalled"
    with pytest.raises(ValueError):
        CompletionOptions(stall_decisions=0)


def deploy_run(tmp_path, backend, **kw) -> Run:
    opts = RunOptions(
        run_dir=tmp_path / "deploy", mode="deploy", tensorboard=False, progress=False, **kw
    )
    return Run(opts, deploy_cfg(), backend, FrontierPolicy())


def test_deploy_run_explores_to_completion_saves_the_map_and_returns(tmp_path) -> None:
    backend = RobotBackend()
    record = deploy_run(tmp_path, backend, return_to_start=True).run()
    assert record["outcome"] in ("policy_done", "no_frontier")
    assert record["rho"] is None and record["steps"] >= 2
    assert backend.sent[-1][:2] == (0.0, 0.0)  # back at the start pose
    assert record["returned_to_start"] == "succeeded"
    saved = load_map(tmp_path / "deploy" / "map.yaml")
    assert np.count_nonzero(saved.grid >= 0) > 0.9 * saved.grid.size  # the room, known
    assert (tmp_path / "deploy" / "map_final.png").exists()
    # A restarted node (respawned) appends and numbers on.
    again = deploy_run(tmp_path, RobotBackend()).run()
    assert again["episode"] == 2
