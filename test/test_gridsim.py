"""The grid model of exploration (explore.gridsim) on small synthetic worlds."""

from __future__ import annotations

import numpy as np
import pytest

from explore.gridsim import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    GridExploration,
    GridSimOptions,
    run_greedy,
    run_lookahead,
)
from explore.policies import FrontierPolicy
from explore.tools import lookahead
from explore.world_gen import GenOptions, generate
from explore.world_io import FREE_PIXEL, OCCUPIED_PIXEL, write_world

RES = 0.1


def two_rooms(tmp_path, door: bool):
    """12 x 6 m inside a 0.1 m outer wall, split at x = 6 m by a wall with an optional 1 m door;
    start (3, 3)."""
    w, h = 120, 60
    occ = np.zeros((h, w), bool)  # row 0 = min y here, flipped for the image
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[:, 60] = True
    if door:
        occ[25:35, 60] = False
    image = np.where(np.flipud(occ), OCCUPIED_PIXEL, FREE_PIXEL).astype(np.uint8)
    return write_world(tmp_path, "rooms", image, RES, (0.0, 0.0), [(3.0, 3.0, 0.0)])


def test_scan_sees_its_room_and_not_behind_the_wall(tmp_path):
    sim = GridExploration(two_rooms(tmp_path, door=False))
    r = sim.o.resolution_m
    row = int(3.0 / r)
    assert sim.known[row, int(1.0 / r)] == FREE
    assert sim.known[row, int(5.8 / r)] == FREE
    assert sim.known[row, int(6.0 / r)] == OCCUPIED  # the dividing wall
    assert (sim.known[:, int(6.4 / r) :] == UNKNOWN).all()
    assert sim.rho() == 1.0  # the closed room is not reachable, so not counted


def test_no_ray_slips_through_a_diagonal_wall(tmp_path):
    # 8 x 8 m at the model's 0.2 m, cut by a wall of cells touching only at their corners.
    n = 40
    occ = np.eye(n, dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    image = np.where(np.flipud(occ), OCCUPIED_PIXEL, FREE_PIXEL).astype(np.uint8)
    world = write_world(tmp_path, "diagonal", image, 0.2, (0.0, 0.0), [(6.0, 2.0, 0.0)])
    sim = GridExploration(world, GridSimOptions(resolution_m=0.2))
    rows, cols = np.indices(occ.shape)
    assert (sim.known[rows > cols] == UNKNOWN).all()  # nothing beyond the wall
    assert np.count_nonzero(sim.known[np.eye(n, dtype=bool)] == OCCUPIED) > 30  # the wall seen
    assert np.count_nonzero(sim.known[(rows < cols) & ~occ] == FREE) > 500  # its own side


def test_resolution_must_be_a_multiple_of_the_worlds(tmp_path):
    with pytest.raises(ValueError, match="whole multiple"):
        GridExploration(two_rooms(tmp_path, door=True), GridSimOptions(resolution_m=0.25))


def test_baseline_explores_through_the_door(tmp_path):
    sim = run_greedy(GridExploration(two_rooms(tmp_path, door=True)), FrontierPolicy())
    assert sim.rho() >= 0.95
    # At least to the door (3 m away) and into the second room, far less than sweeping it.
    assert 3.0 < sim.path_m < 20.0
    assert 1 <= sim.decisions <= 10


def generated(tmp_path, seed: int):
    # Doors of at least 1 m: a narrower one shows less frontier than the baseline's 0.75 m
    # minimum on the model's 0.2 m cells, and the baseline leaves the room behind it.
    image, origin, start = generate(GenOptions(door_min_m=1.0, door_max_m=1.2, seed=seed))
    return write_world(tmp_path, f"gen_{seed}", image, GenOptions.resolution_m, origin, [start])


@pytest.mark.parametrize("seed", [0, 1])
def test_lookahead_is_never_longer_than_the_baseline(tmp_path, seed):
    # Rollout improvement: the baseline's own choice is always a candidate and the baseline is
    # deterministic, so the lookahead's episode cannot end later.
    world = generated(tmp_path, seed)
    options = GridSimOptions(explored_goal_radius_m=0.4)
    base = run_greedy(GridExploration(world, options), FrontierPolicy())
    ahead = run_lookahead(GridExploration(world, options), FrontierPolicy(), k=3)
    assert base.rho() >= 0.95 and ahead.rho() >= 0.95
    assert ahead.path_m <= base.path_m + 1e-9


def test_lookahead_with_one_candidate_is_the_baseline(tmp_path):
    world = generated(tmp_path, 2)
    base = run_greedy(GridExploration(world), FrontierPolicy())
    ahead = run_lookahead(GridExploration(world), FrontierPolicy(), k=1)
    assert ahead.path_m == pytest.approx(base.path_m, abs=1e-9)
    assert ahead.decisions == base.decisions


def test_tool_writes_totals(tmp_path):
    world = generated(tmp_path, 0)
    out = tmp_path / "out.json"
    assert lookahead.main(["--worlds", str(world), "--k", "2", "--json", str(out), "--quiet"]) == 0
    import json

    d = json.loads(out.read_text())
    assert d["totals_m"]["lookahead"] <= d["totals_m"]["baseline"] + 1e-9
    assert d["per_world"]["gen_0"]["baseline"]["completed"]


def test_backend_runs_an_episode_of_any_policy(tmp_path):
    from explore.decision import AgentConfig
    from explore.exploration import Episode
    from explore.gridsim import GridBackend
    from explore.tools.evaluate import run_episode

    world = generated(tmp_path, 0)
    episode = Episode(AgentConfig(), GridBackend(world, GridSimOptions()))
    out = run_episode(episode, FrontierPolicy(), step_limit=64, path_limit_m=1000.0)
    assert out["ended"] == "completed" and out["success"]
    assert out["path_length_m"] > 0.0 and out["decisions"] >= 1


def test_backend_random_starts_are_seeded(tmp_path):
    from explore.gridsim import GridBackend

    world = generated(tmp_path, 0)
    a = [GridBackend(world, start_mode="random", seed=3).reset().pose for _ in range(2)]
    b = GridBackend(world, start_mode="random", seed=4).reset().pose
    assert a[0] == a[1] and a[0] != b
    with pytest.raises(ValueError, match="start_mode"):
        GridBackend(world, start_mode="list")


def test_evaluate_takes_the_grid_backend(tmp_path):
    from explore.tools import evaluate

    world = generated(tmp_path, 1)
    out = tmp_path / "eval.json"
    argv = ["--backend", "grid", "--worlds", str(world), "--policy", "frontier", "--episodes", "1"]
    argv += ["--start_mode", "", "--nav_set", "explored_goal_radius_m=0.4"]
    assert evaluate.main([*argv, "--json", str(out), "--quiet"]) == 0
    import json

    assert json.loads(out.read_text())["overall"]["episodes"] == 1


def test_train_takes_the_grid_backend(tmp_path):
    from explore.tools import train

    world = generated(tmp_path, 0)
    run_dir = tmp_path / "run"
    argv = ["--backend", "grid", "--world", str(world), "--steps", "4", "--run_dir", str(run_dir)]
    assert train.main([*argv, "--render_every", "0"]) == 0
    assert (run_dir / "checkpoint.pt").exists()
    # A resume under other navigation settings is refused; under the same ones it goes on.
    resume = [*argv[:-3], "8", *argv[-2:], "--render_every", "0", "--resume"]
    assert train.main([*resume, "--nav_set", "explored_goal_radius_m=0.4"]) == 2
    assert train.main(resume) == 0


def test_rotation_counts_turns_between_scans_not_grid_zigzags(tmp_path):
    sim = GridExploration(two_rooms(tmp_path, door=True))
    assert sim.navigate((5.05, 3.05))  # due east, the start heading
    assert sim.path_m == pytest.approx(2.0, abs=0.21)
    assert sim.rotation_rad == pytest.approx(0.0, abs=1e-9)
    assert sim.navigate((5.05, 5.05))  # then due north: one quarter turn
    assert sim.rotation_rad == pytest.approx(np.pi / 2, abs=0.2)
