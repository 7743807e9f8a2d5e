"""Procedural worlds: one building per seed, connected for the robot, loadable by the core, and
explorable by the frontier baseline on the real core backend."""

import numpy as np
import pytest
from scipy import ndimage

from explore import _core
from explore.tools import gen_worlds
from explore.world_gen import GenOptions, generate
from explore.world_io import FREE_PIXEL, OCCUPIED_PIXEL


def test_a_seed_gives_one_building_and_seeds_differ() -> None:
    a, origin, start = generate(GenOptions(seed=3))
    b, _, start_b = generate(GenOptions(seed=3))
    np.testing.assert_array_equal(a, b)
    assert start == start_b
    assert not np.array_equal(a, generate(GenOptions(seed=4))[0])
    # 12 x 9 m at 0.05 m plus the one-cell unknown border.
    assert a.shape == (182, 242) and origin == (-0.05, -0.05)


@pytest.mark.parametrize("seed", [0, 1, 2, 10_000])
def test_free_space_is_one_region_for_the_robot(seed) -> None:
    o = GenOptions(seed=seed)
    image, origin, start = generate(o)
    walls = image == OCCUPIED_PIXEL
    r = int(np.ceil(o.clearance_m / o.resolution_m))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    reachable = ~ndimage.binary_dilation(walls, structure=xx**2 + yy**2 <= r * r)
    reachable &= image == FREE_PIXEL
    labels, _ = ndimage.label(reachable)
    sizes = np.bincount(labels.ravel())[1:]
    assert sizes.max() >= 0.98 * sizes.sum()
    # The start pose lies in that region (image row 0 = max y).
    col = int((start[0] - origin[0]) / o.resolution_m)
    row = image.shape[0] - 1 - int((start[1] - origin[1]) / o.resolution_m)
    assert labels[row, col] == np.argmax(sizes) + 1


def test_bad_options_are_refused() -> None:
    with pytest.raises(ValueError, match="twice"):
        GenOptions(min_room_m=3.0, max_room_m=5.0)
    with pytest.raises(ValueError, match="door"):
        GenOptions(door_min_m=1.5, door_max_m=1.0)


def test_generated_worlds_load_and_explore(tmp_path, capsys) -> None:
    assert gen_worlds.main(["--seeds", "5,10001", "--out", str(tmp_path)]) == 0
    for seed in (5, 10001):
        world = _core.load_world(str(tmp_path / f"gen_{seed}.yaml"))
        assert world.map.resolution_m == pytest.approx(0.05)
    from explore.tools import evaluate

    rc = evaluate.main(
        [
            "--worlds",
            str(tmp_path / "gen_5.yaml"),
            "--policy",
            "frontier",
            "--episodes",
            "1",
            "--step_limit",
            "6",
            "--quiet",
            "--json",
            str(tmp_path / "r.json"),
        ]
    )
    assert rc == 0
    import json

    rho = json.loads((tmp_path / "r.json").read_text())["per_world"]["gen_5"]["exploration_rate"]
    assert rho["mean"] > 0.3  # six frontier goals into a fresh 12 x 9 m building


def test_a_world_set_draws_a_building_per_episode(tmp_path) -> None:
    from explore import config
    from explore.env import WorldSetBackend

    worlds = config.resolve_worlds("gen:20:23", cache_dir=tmp_path)
    assert not list(tmp_path.glob("*.yaml"))  # written when first used
    assert [w.name for w in worlds] == ["gen_20.yaml", "gen_21.yaml", "gen_22.yaml"]
    assert config.resolve_worlds(tmp_path) == list(worlds)  # the folder form
    backend = WorldSetBackend(worlds, seed=1)
    # The configuration is read once: a run keeps it however the YAML files change meanwhile.
    reads = []
    real_load = config.load_env_options
    config.load_env_options = lambda *a, **k: reads.append(1) or real_load(*a, **k)
    try:
        names = set()
        for _ in range(5):
            obs = backend.reset()
            names.add(backend.world_name)
            assert obs.map.grid.size > 0 and backend.truth_free_area_m2() > 10.0
    finally:
        config.load_env_options = real_load
    assert len(names) >= 2
    assert not reads
    with pytest.raises(ValueError, match="gen:FIRST_SEED"):
        config.resolve_worlds("gen:oops")
