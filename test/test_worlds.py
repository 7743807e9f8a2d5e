"""World files: the shipped worlds load and are sane, build_worlds reproduces them, malformed
worlds are refused naming the file, and import_map converts the external maps of
shared/anchors/maps (DungeonMaps PNG, HouseExpo JSON) into loadable worlds."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image
from scipy import ndimage

from explore import _core, world_specs
from explore.tools import import_map
from explore.world_io import FREE_PIXEL, OCCUPIED_PIXEL, write_wall_world, write_world

REPO = Path(__file__).resolve().parents[1]
WORLDS_DIR = REPO / "worlds"
SHARED = REPO.parent / "shared"
MAPS = SHARED / "anchors" / "maps"
DUNGEON_DIR = MAPS / "dungeon" / "test_ariadne100"
HOUSEEXPO_DIR = MAPS / "houseexpo" / "json"

SHIPPED = sorted(WORLDS_DIR.glob("*.yaml"))
HULL_HALF_DIAGONAL_M = 0.5 * math.hypot(0.22, 0.18)  # robot hull 0.22 x 0.18 m

FREE, OCCUPIED = 0, 100


def free_mask(world) -> np.ndarray:
    """Free cells, [row, col] with row 0 = min y."""
    return np.asarray(world.map.cells) == FREE


def cell_of(world, x: float, y: float) -> tuple[int, int]:
    """(row, col) of the cell holding world point (x, y)."""
    m = world.map
    col = math.floor((x - m.origin_x_m) / m.resolution_m)
    row = math.floor((y - m.origin_y_m) / m.resolution_m)
    return row, col


def touches_edge(labels: np.ndarray, label: int) -> bool:
    edge = np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]])
    return bool((edge == label).any())


def inside_components(mask: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """4-connected components of mask and the labels of those that do not touch the map edge.

    The wall worlds are drawn with free margin outside their outer walls (world_io); that free
    ring touches the edge and is not part of the building.
    """
    labels, n = ndimage.label(mask)  # default structure: 4-connectivity
    return labels, [k for k in range(1, n + 1) if not touches_edge(labels, k)]


def require_anchors(folder: Path) -> None:
    if not folder.is_dir():
        pytest.skip(f"shared anchors not found at {folder}")


# (a) every shipped world loads, has free space and starts in a free cell -------------------


def test_worlds_are_shipped() -> None:
    names = {p.stem for p in SHIPPED}
    assert {s.name for s in world_specs.ALL_WORLDS} <= names
    assert {"simple", "complex", "office", "hall", "maze"} <= names


@pytest.mark.parametrize("yaml_path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_world_loads(yaml_path: Path) -> None:
    world = _core.load_world(str(yaml_path))
    assert world.map.width > 0 and world.map.height > 0
    assert world.map.count_free() > 0
    assert int(free_mask(world).sum()) == world.map.count_free()
    assert world.start_poses, "shipped worlds define their start pose"
    cells = np.asarray(world.map.cells)
    for p in world.start_poses:
        row, col = cell_of(world, p.x, p.y)
        assert 0 <= row < world.map.height and 0 <= col < world.map.width
        assert cells[row, col] == FREE


# (b) build_worlds reproduces the committed worlds ------------------------------------------


@pytest.mark.parametrize("spec", world_specs.ALL_WORLDS, ids=lambda s: s.name)
def test_regenerated_world_matches_committed(spec, tmp_path: Path) -> None:
    new_yaml = write_wall_world(spec, tmp_path)
    old_yaml = WORLDS_DIR / f"{spec.name}.yaml"
    assert old_yaml.exists(), f"{old_yaml} missing: run scripts/build_worlds"
    assert yaml.safe_load(new_yaml.read_text()) == yaml.safe_load(old_yaml.read_text()), (
        f"{old_yaml} is stale: run scripts/build_worlds {spec.name}"
    )
    new_png = np.asarray(Image.open(tmp_path / f"{spec.name}.png"))
    old_png = np.asarray(Image.open(WORLDS_DIR / f"{spec.name}.png"))
    assert new_png.shape == old_png.shape
    assert np.array_equal(new_png, old_png), f"{spec.name}.png is stale: run scripts/build_worlds"


def test_world_names_are_unique() -> None:
    names = [s.name for s in world_specs.ALL_WORLDS]
    assert len(names) == len(set(names))
    assert world_specs.ALL_WORLDS == world_specs.TRAINING_WORLDS + world_specs.TEST_WORLDS


# (c) the free space inside each shipped world is one region that holds the start -----------


@pytest.mark.parametrize("yaml_path", SHIPPED, ids=lambda p: p.stem)
def test_free_space_is_one_region_with_the_start(yaml_path: Path) -> None:
    world = _core.load_world(str(yaml_path))
    labels, inside = inside_components(free_mask(world))
    row, col = cell_of(world, world.start_poses[0].x, world.start_poses[0].y)
    start_label = int(labels[row, col])
    assert start_label != 0
    assert not touches_edge(labels, start_label), "outer walls do not close the building"
    assert inside == [start_label], f"{len(inside)} separate free regions inside the walls"


@pytest.mark.parametrize("spec", world_specs.TEST_WORLDS, ids=lambda s: s.name)
def test_test_world_geometry(spec) -> None:
    world = _core.load_world(str(WORLDS_DIR / f"{spec.name}.yaml"))
    m = world.map
    assert m.resolution_m == pytest.approx(0.025)
    for side in (m.width * m.resolution_m, m.height * m.resolution_m):
        assert 6.0 <= side <= 11.0
    assert len(world.start_poses) == 1
    cells = np.asarray(m.cells)
    clearance = ndimage.distance_transform_edt(cells != OCCUPIED) * m.resolution_m
    p = world.start_poses[0]
    assert clearance[cell_of(world, p.x, p.y)] - 0.5 * m.resolution_m >= 0.4
    # Every room is reachable by the robot's hull, not just by a point: the cells whose centre
    # clears the half-diagonal of the hull still form one region inside the walls.
    roomy = clearance - 0.5 * m.resolution_m > HULL_HALF_DIAGONAL_M
    labels, inside = inside_components(roomy)
    assert len(inside) == 1
    assert labels[cell_of(world, p.x, p.y)] == inside[0]
    # Not a copy of a training map.
    for train in world_specs.TRAINING_WORLDS:
        other = _core.load_world(str(WORLDS_DIR / f"{train.name}.yaml"))
        same = (other.map.width, other.map.height) == (m.width, m.height)
        assert not same or not np.array_equal(np.asarray(other.map.cells), cells)


# (d) malformed worlds are refused, naming the file -----------------------------------------


def _small_world(tmp_path: Path, name: str, start=(0.3, 0.3, 0.0)) -> Path:
    image = np.full((20, 20), FREE_PIXEL, dtype=np.uint8)
    image[:, 10] = OCCUPIED_PIXEL  # a wall down the middle, x in [0.5, 0.55)
    return write_world(tmp_path, name, image, 0.05, (0.0, 0.0), start_poses=[start])


def test_small_world_is_accepted(tmp_path: Path) -> None:
    world = _core.load_world(str(_small_world(tmp_path, "ok")))
    assert world.map.count_free() == 20 * 19


def test_missing_image_is_refused(tmp_path: Path) -> None:
    path = _small_world(tmp_path, "noimage")
    (tmp_path / "noimage.png").unlink()
    with pytest.raises(_core.WorldError, match="noimage.yaml") as err:
        _core.load_world(str(path))
    assert "noimage.png" in str(err.value) and "does not exist" in str(err.value)


def test_missing_world_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="nothere.yaml"):
        _core.load_world(str(tmp_path / "nothere.yaml"))


def test_bad_yaml_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "badyaml.yaml"
    path.write_text("image: [unclosed\nresolution: 0.05\n")
    with pytest.raises(_core.WorldError, match="badyaml.yaml") as err:
        _core.load_world(str(path))
    assert "YAML" in str(err.value)


def test_missing_key_is_refused(tmp_path: Path) -> None:
    path = _small_world(tmp_path, "nores")
    doc = yaml.safe_load(path.read_text())
    del doc["resolution"]
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(_core.WorldError, match="nores.yaml.*resolution"):
        _core.load_world(str(path))


def test_no_free_space_is_refused(tmp_path: Path) -> None:
    image = np.full((10, 10), OCCUPIED_PIXEL, dtype=np.uint8)
    path = write_world(tmp_path, "solid", image, 0.05, (0.0, 0.0))
    with pytest.raises(_core.WorldError, match="solid.yaml") as err:
        _core.load_world(str(path))
    assert "no free space" in str(err.value)


def test_start_inside_a_wall_is_refused(tmp_path: Path) -> None:
    path = _small_world(tmp_path, "startwall", start=(0.52, 0.5, 0.0))
    with pytest.raises(_core.WorldError, match="startwall.yaml") as err:
        _core.load_world(str(path))
    assert "inside a wall" in str(err.value)


def test_start_outside_the_map_is_refused(tmp_path: Path) -> None:
    path = _small_world(tmp_path, "startout", start=(5.0, 0.5, 0.0))
    with pytest.raises(_core.WorldError, match="startout.yaml.*outside the map"):
        _core.load_world(str(path))


def test_undecodable_image_is_refused(tmp_path: Path) -> None:
    path = _small_world(tmp_path, "garbage")
    (tmp_path / "garbage.png").write_bytes(b"not a png at all")
    with pytest.raises(_core.WorldError, match="garbage.png"):
        _core.load_world(str(path))


# (e) import_map converts the external maps -------------------------------------------------


def _manifest(folder: Path) -> dict[str, dict[str, str]]:
    path = folder / "manifest.csv"
    if not path.exists():
        return {}
    with path.open(newline="") as f:
        return {row["file"]: row for row in csv.DictReader(f)}


DUNGEON_MAPS = ["img_9999.png", "img_9900.png"]  # ARiADNE's test episodes 0 and 99
HOUSEEXPO_MAPS = ["1f99717550c31ae321ca2313edceedcc.json", "3a977bda0c177c31c8c64e8076562d5a.json"]


def test_import_dungeon_maps(tmp_path: Path, capsys) -> None:
    require_anchors(DUNGEON_DIR)
    res = 0.1
    sources = [DUNGEON_DIR / n for n in DUNGEON_MAPS]
    summary = tmp_path / "dungeon.json"
    argv = ["--format", "dungeon", "--resolution", str(res), "--out", str(tmp_path / "w")]
    rc = import_map.main([*argv, "--json", str(summary), *map(str, sources)])
    assert rc == 0
    out = capsys.readouterr().out
    records = json.loads(summary.read_text())
    assert [Path(r["source"]).name for r in records] == DUNGEON_MAPS
    manifest = _manifest(DUNGEON_DIR)
    for src, rec in zip(sources, records, strict=True):
        assert src.name in out
        world = _core.load_world(rec["world"])
        assert Path(rec["world"]) == tmp_path / "w" / f"{src.stem}.yaml"
        assert (world.map.width, world.map.height) == (rec["width"], rec["height"]) == (640, 480)
        assert world.map.count_free() == rec["free_cells"]
        assert world.map.origin_x_m == 0.0 and world.map.origin_y_m == 0.0
        assert len(world.start_poses) == 1
        p = world.start_poses[0]
        assert [p.x, p.y, p.yaw] == pytest.approx(rec["start"])
        row, col = cell_of(world, p.x, p.y)
        assert np.asarray(world.map.cells)[row, col] == FREE
        # Image row 0 is max y: the start's image pixel is (x = col, y = H - 1 - row).
        img_x, img_y = col, world.map.height - 1 - row
        if src.name in manifest:
            m = manifest[src.name]
            assert (img_x, img_y) == (int(m["start_x"]), int(m["start_y"]))
            assert rec["free_cells"] == int(m["free_px"])
        # The start is inside the yellow block of the source image.
        rgb = np.asarray(Image.open(src).convert("RGB"))
        assert tuple(rgb[img_y, img_x]) == (255, 216, 0)


def test_import_houseexpo_maps(tmp_path: Path) -> None:
    require_anchors(HOUSEEXPO_DIR)
    res = 0.025
    sources = [HOUSEEXPO_DIR / n for n in HOUSEEXPO_MAPS]
    summary = tmp_path / "houseexpo.json"
    argv = ["--format", "houseexpo", "--resolution", str(res), "--out", str(tmp_path)]
    assert import_map.main([*argv, "--json", str(summary), *map(str, sources)]) == 0
    records = json.loads(summary.read_text())
    assert len(records) == len(sources)
    for src, rec in zip(sources, records, strict=True):
        doc = json.loads(src.read_text())
        world = _core.load_world(rec["world"])
        assert world.start_poses == [] and rec["start"] is None
        free = free_mask(world)
        area = import_map.polygon_area(np.asarray(doc["verts"], dtype=float))
        assert free.sum() * res * res == pytest.approx(area, rel=0.03)
        # World coordinates are the JSON's metres: origin = bbox.min - 1 cell, and the free
        # cells span the bbox.
        lo, hi = doc["bbox"]["min"], doc["bbox"]["max"]
        assert world.map.origin_x_m == pytest.approx(lo[0] - res)
        assert world.map.origin_y_m == pytest.approx(lo[1] - res)
        rows, cols = np.nonzero(free)
        x0 = world.map.origin_x_m + cols.min() * res
        x1 = world.map.origin_x_m + (cols.max() + 1) * res
        y0 = world.map.origin_y_m + rows.min() * res
        y1 = world.map.origin_y_m + (rows.max() + 1) * res
        assert [x0, y0] == pytest.approx(lo, abs=res)
        assert [x1, y1] == pytest.approx(hi, abs=res)
        # A 1-cell occupied border all round, and one free region.
        cells = np.asarray(world.map.cells)
        for edge in (cells[0], cells[-1], cells[:, 0], cells[:, -1]):
            assert (edge == OCCUPIED).all()
        assert ndimage.label(free)[1] == 1


def test_houseexpo_area_at_coarser_resolutions(tmp_path: Path) -> None:
    require_anchors(HOUSEEXPO_DIR)
    for res in (0.05, 0.0625):
        for name in HOUSEEXPO_MAPS:
            src = HOUSEEXPO_DIR / name
            imported = import_map.load_houseexpo(src, res)
            verts = np.asarray(json.loads(src.read_text())["verts"], dtype=float)
            area = import_map.polygon_area(verts)
            assert imported.free_cells * res * res == pytest.approx(area, rel=0.03)


def test_polygon_area() -> None:
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 3.0], [0.0, 3.0]])
    assert import_map.polygon_area(square) == pytest.approx(6.0)
    assert import_map.polygon_area(square[::-1]) == pytest.approx(6.0)


def test_import_synthetic_houseexpo(tmp_path: Path) -> None:
    """An L-shaped house: exact area and metre coordinates, without the shared anchors."""
    verts = [[1.0, 1.0], [4.0, 1.0], [4.0, 2.0], [2.0, 2.0], [2.0, 3.0], [1.0, 3.0]]
    src = tmp_path / "ell.json"
    src.write_text(json.dumps({"verts": verts, "bbox": {"min": [1.0, 1.0], "max": [4.0, 3.0]}}))
    argv = ["--format", "houseexpo", "--resolution", "0.05", "--out", str(tmp_path / "w")]
    assert import_map.main([*argv, str(src)]) == 0
    world = _core.load_world(str(tmp_path / "w" / "ell.yaml"))
    assert (world.map.width, world.map.height) == (62, 42)
    assert world.map.count_free() == 1600  # 4 m^2 at 0.05 m
    cells = np.asarray(world.map.cells)
    assert cells[cell_of(world, 3.5, 1.5)] == FREE
    assert cells[cell_of(world, 3.5, 2.5)] == OCCUPIED
    assert cells[cell_of(world, 1.5, 2.5)] == FREE


def test_import_synthetic_dungeon(tmp_path: Path) -> None:
    """A DungeonMaps-style image: start element 127 of the yellow block, rows flipped to y."""
    rgb = np.full((48, 64, 3), 127, dtype=np.uint8)
    rgb[8:40, 8:56] = (195, 195, 194)
    rgb[20:36, 30:46] = (255, 216, 0)  # 16x16 start block, top-left pixel (x=30, y=20)
    src = tmp_path / "tiny.png"
    Image.fromarray(rgb).convert("RGBA").save(src)
    argv = ["--format", "dungeon", "--resolution", "0.5", "--out", str(tmp_path / "w")]
    assert import_map.main([*argv, str(src)]) == 0
    world = _core.load_world(str(tmp_path / "w" / "tiny.yaml"))
    assert world.map.count_free() == 32 * 48
    # Element 127 in row-major order: row 20 + 7, column 30 + 15.
    p = world.start_poses[0]
    assert (p.x, p.y, p.yaw) == pytest.approx(((45 + 0.5) * 0.5, (48 - 27 - 0.5) * 0.5, 0.0))


# (f) import_map refuses bad input with the file name and a non-zero exit -------------------


def _run_import(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(REPO / "scripts" / "import_map"), *args],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )


def _bad_inputs(tmp_path: Path) -> list[tuple[str, Path, str]]:
    not_png = tmp_path / "notapng.png"
    not_png.write_text("hello")
    no_verts = tmp_path / "noverts.json"
    no_verts.write_text(json.dumps({"id": "x", "bbox": {"min": [0, 0], "max": [1, 1]}}))
    bad_json = tmp_path / "badjson.json"
    bad_json.write_text("{not json")
    no_free = tmp_path / "nofree.json"
    no_free.write_text(json.dumps({"verts": [[0, 0], [0.001, 0], [0, 0.001]]}))
    all_wall = tmp_path / "allwall.png"
    Image.new("RGBA", (32, 24), (127, 127, 127, 255)).save(all_wall)
    no_start = tmp_path / "nostart.png"
    Image.new("RGBA", (32, 24), (195, 195, 194, 255)).save(no_start)
    return [
        ("dungeon", tmp_path / "missing.png", "no such file"),
        ("dungeon", not_png, "not a PNG"),
        ("dungeon", all_wall, "no free space"),
        ("dungeon", no_start, "no robot start"),
        ("houseexpo", tmp_path / "missing.json", "no such file"),
        ("houseexpo", no_verts, "verts"),
        ("houseexpo", bad_json, "bad JSON"),
        ("houseexpo", no_free, "no free space"),
    ]


def test_import_map_refuses_bad_files(tmp_path: Path) -> None:
    for fmt, path, why in _bad_inputs(tmp_path):
        out = tmp_path / "out"
        proc = _run_import("--format", fmt, "--resolution", "0.1", "--out", str(out), str(path))
        assert proc.returncode != 0, (fmt, path)
        assert str(path) in proc.stderr and why in proc.stderr, proc.stderr
        assert "Traceback" not in proc.stderr, proc.stderr
        assert not (out / f"{path.stem}.yaml").exists()


def test_import_map_converts_the_good_files_and_fails_overall(tmp_path: Path) -> None:
    good = tmp_path / "good.json"
    good.write_text(json.dumps({"verts": [[0, 0], [2, 0], [2, 2], [0, 2]]}))
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    summary = tmp_path / "summary.json"
    argv = ["--format", "houseexpo", "--resolution", "0.1", "--out", str(tmp_path / "w")]
    proc = _run_import(*argv, "--json", str(summary), str(bad), str(good))
    assert proc.returncode == 1
    assert str(bad) in proc.stderr and "Traceback" not in proc.stderr
    assert "good.json" in proc.stdout
    records = json.loads(summary.read_text())
    assert [Path(r["source"]).name for r in records] == ["good.json"]
    assert records[0]["free_cells"] == 400
    assert _core.load_world(records[0]["world"]).map.count_free() == 400


def test_import_map_usage_errors(tmp_path: Path) -> None:
    proc = _run_import("--format", "dungeon", "--resolution", "0", "--out", str(tmp_path), "x.png")
    assert proc.returncode == 2 and "--resolution" in proc.stderr
    proc = _run_import("--format", "pgm", "--resolution", "0.1", "--out", str(tmp_path), "x.png")
    assert proc.returncode == 2


def test_a_relative_world_path_resolves_to_an_absolute_one(monkeypatch, tmp_path) -> None:
    from explore import config

    monkeypatch.chdir(config.PACKAGE_DIR)
    # roslaunch starts nodes in another directory: a relative path must not travel as is.
    p = config.resolve_world("worlds/simple.yaml")
    assert p.is_absolute() and p.exists()
