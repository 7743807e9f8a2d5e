"""The utility frontier policy (explore.policies) and its policy search
(explore.tools.policy_search) on small synthetic grids and generated worlds."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from explore.exploration import Episode
from explore.gridsim import GridBackend
from explore.policies import (
    UTILITY_FEATURES,
    Frontier,
    FrontierPolicy,
    UtilityFrontierPolicy,
    UtilityOptions,
    load_utility_policy,
    utility_features,
    visible_unknown_m2,
)
from explore.tools import evaluate, policy_search
from explore.world_gen import GenOptions, generate
from explore.world_io import write_world

RES = 0.1


def test_view_of_open_unknown_space_is_the_disc():
    grid = np.full((100, 100), -1, np.int8)
    (a,) = visible_unknown_m2(grid, 65, RES, (0.0, 0.0), np.array([[5.0, 5.0]]), (2.0,))
    # Samples every half cell from r = 0, each r dr dtheta: within a few percent of pi r^2.
    assert a[0] == pytest.approx(math.pi * 4.0, rel=0.06)


def test_view_stops_at_walls_and_counts_only_unknown():
    grid = np.full((100, 100), -1, np.int8)
    grid[40:61, 40:61] = 0  # a free 2 m box around the point
    ring = np.zeros_like(grid, bool)
    ring[39:62, 39:62] = True
    ring[40:61, 40:61] = False
    grid[ring] = 100  # walled in
    (a,) = visible_unknown_m2(grid, 65, RES, (0.0, 0.0), np.array([[5.05, 5.05]]), (4.0,))
    assert a[0] == 0.0
    grid[ring & (np.arange(100)[None, :] >= 50)] = -1  # the east half of the wall unknown
    (a,) = visible_unknown_m2(grid, 65, RES, (0.0, 0.0), np.array([[5.05, 5.05]]), (4.0,))
    # It sees east through the gap: less than the half disc (the box is free), more than none.
    assert 0.0 < a[0] < 0.5 * math.pi * 16.0


def test_wall_margin_closes_gaps_in_a_wall():
    res = 0.05
    grid = np.full((100, 100), -1, np.int8)
    grid[:, :50] = 0  # known free west half, unknown east half
    grid[:, 50] = 100  # a wall between them
    grid[48, 50] = 0  # with a one-cell gap, as SLAM grids draw walls
    point = np.array([[2.0, 2.425]])  # two cells west of the gap's row
    (leaky,) = visible_unknown_m2(grid, 65, res, (0.0, 0.0), point, (2.0,))
    (closed,) = visible_unknown_m2(grid, 65, res, (0.0, 0.0), point, (2.0,), wall_margin_m=0.1)
    assert leaky[0] > 0.0 and closed[0] == 0.0
    # Rounded down to whole cells: no margin on 0.2 m cells, where a gap is a real door.
    coarse = np.full((25, 25), -1, np.int8)
    coarse[:, :12] = 0
    coarse[:, 12] = 100
    coarse[12, 12] = 0
    point = np.array([[2.0, 2.5]])
    a = visible_unknown_m2(coarse, 65, 0.2, (0.0, 0.0), point, (2.0,), wall_margin_m=0.1)
    b = visible_unknown_m2(coarse, 65, 0.2, (0.0, 0.0), point, (2.0,))
    assert a[0, 0] == b[0, 0] > 0.0


def test_features_of_two_frontiers():
    grid = np.zeros((50, 50), np.int8)
    lengths = np.full(grid.shape, np.inf, np.float32)
    lengths[10, 10], lengths[10, 40] = 1.0, 4.0  # (x, y) = (1.05, 1.05) and (4.05, 1.05)
    ranked = [
        Frontier(1.0, 0.9, (1.05, 1.05), (1.0, 1.0)),
        Frontier(2.0, 3.9, (4.05, 1.05), (4.0, 1.0)),
        Frontier(0.8, 2.0, (2.05, 3.05), (2.0, 3.0)),  # no path: longest + straight line
    ]
    # Views short of the grid's edge (beyond it is unknown).
    o = UtilityOptions(view_range_m=0.8, near_range_m=0.5, neighbour_radius_m=2.9)
    phi = utility_features(o, ranked, grid, 65, RES, (0.0, 0.0), lengths)
    col = {name: phi[:, i] for i, name in enumerate(UTILITY_FEATURES)}
    np.testing.assert_allclose(col["path_m"], [1.0, 4.0, 6.0])
    np.testing.assert_allclose(col["size_m"], [1.0, 2.0, 0.8])
    np.testing.assert_allclose(col["distance_m"], [0.9, 3.9, 2.0])
    np.testing.assert_allclose(col["view_m2"], 0.0)  # nothing unknown
    np.testing.assert_allclose(col["isolation_m"], [math.sqrt(5.0), math.sqrt(8.0), math.sqrt(5.0)])
    np.testing.assert_allclose(col["neighbours"], [1, 1, 2])
    np.testing.assert_allclose(col["rank"], [0, 1, 2])


def generated(tmp_path, seed: int):
    image, origin, start = generate(GenOptions(door_min_m=1.0, door_max_m=1.2, seed=seed))
    return write_world(tmp_path, f"gen_{seed}", image, GenOptions.resolution_m, origin, [start])


def grid_episode(world, policy) -> dict:
    cfg = evaluate.load_agent_config(evaluate.config.CONFIG_DIR / "agent.yaml")
    cfg.episode.completion_ratio, cfg.episode.default_completion_ratio = {}, 0.95
    return evaluate.run_episode(Episode(cfg, GridBackend(world)), policy, 60, 500.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_default_weights_are_the_frontier_baseline(tmp_path, seed):
    world = generated(tmp_path, seed)
    base = grid_episode(world, FrontierPolicy())
    utility = grid_episode(world, UtilityFrontierPolicy())
    assert utility["decisions"] == base["decisions"] > 1
    assert utility["path_length_m"] == base["path_length_m"]


def test_model_file_errors_are_clear(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="utility model"):
        load_utility_policy(bad)
    bad.write_text(json.dumps({"options": {"weights": [1.0, 2.0]}}))
    with pytest.raises(ValueError, match="2 weights for 8 features"):
        load_utility_policy(bad)
    with pytest.raises(ValueError, match="utility model"):
        load_utility_policy(tmp_path / "missing.json")


def test_cem_refit_takes_the_elite_and_keeps_fixed_coordinates():
    samples = np.array([[1.0, 0.0], [1.0, 2.0], [1.0, 4.0], [1.0, 10.0]])
    scores = np.array([3.0, 1.0, 2.0, 0.5])
    mean, std = policy_search.cem_refit(samples, scores, n_elite=2, min_std=0.1)
    np.testing.assert_allclose(mean, [1.0, 6.0])  # samples 3 and 1
    np.testing.assert_allclose(std, [0.0, 4.0])
    _, std = policy_search.cem_refit(samples, scores, n_elite=1, min_std=0.1)
    np.testing.assert_allclose(std, [0.0, 0.1])  # one elite: the least spread


def test_objective_counts_an_incomplete_episode_as_the_budget():
    assert policy_search.objective([(10.0, True), (20.0, False)], 100.0) == 110.0
    assert policy_search.objective([(150.0, False)], 100.0) == 150.0


def test_search_writes_a_model_that_evaluate_runs_and_resumes(tmp_path):
    world = generated(tmp_path, 0)
    out = tmp_path / "utility.json"
    common = ["--worlds", str(world), "--out", str(out), "--population", "2", "--elite", "1"]
    common += ["--jobs", "1", "--quiet", "--step_limit", "40", "--path_limit_m", "300"]
    assert policy_search.main([*common, "--generations", "1"]) == 0
    model = json.loads(out.read_text())
    assert model["policy"] == "utility" and model["features"] == list(UTILITY_FEATURES)
    assert len(model["search"]["history"]) == 1
    # The first candidate is the mean: the baseline's ranking with the path for the distance.
    first = model["search"]["history"][0]
    assert first["mean_weights"][UTILITY_FEATURES.index("path_m")] == 1.0
    assert model["search"]["best"]["objective_m"] <= first["mean_objective_m"]
    assert policy_search.main([*common, "--generations", "2", "--resume"]) == 0
    model2 = json.loads(out.read_text())
    assert len(model2["search"]["history"]) == 2
    assert model2["search"]["history"][0] == first
    assert policy_search.main([*common, "--generations", "2", "--resume"]) == 0  # done: no-op
    result = tmp_path / "eval.json"
    args = ["--backend", "grid", "--worlds", str(world), "--policy", "utility"]
    args += ["--checkpoint", str(out), "--episodes", "1", "--start_mode", "", "--quiet"]
    assert evaluate.main([*args, "--json", str(result)]) == 0
    assert json.loads(result.read_text())["checkpoint"] == str(out)
    # Its learning curve: one row per generation, and a picture.
    from explore.tools import render_tool

    png = tmp_path / "search.png"
    assert render_tool.main(["search", str(out), "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000
    assert render_tool.main(["search", str(result), "--out", str(png)]) == 2  # not a model
