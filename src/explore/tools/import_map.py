"""Converts external exploration maps into worlds (map_server YAML + PNG, worlds/README.md).

Formats (shared/anchors/maps/README.md):

* dungeon: a DungeonMaps PNG (Chen et al. 2019, also used by ARiADNE). Gray as skimage's
  as_gray gives it (0.2125 R + 0.7154 G + 0.0721 B, times 255, truncated): free where gray > 150,
  obstacle elsewhere. The 16 x 16 yellow block (gray 208) is the robot start; as in the original
  code it is element 127 of np.nonzero(gray == 208), read as (x = column, y = row). The source has
  no metric scale: --resolution picks one (e.g. 0.1 m/px gives 64 x 48 m). The world origin is
  the image's lower-left corner, so image row 0 is max y; the start pose keeps yaw 0.
* houseexpo: a HouseExpo JSON (Li et al. 2019). The `verts` outer-wall polygon (metres) is drawn
  filled (free inside, occupied outside) at --resolution with a 1-pixel occupied border, as in
  PseudoSLAM's jsonReader; a cell is free when more than half of it lies inside the polygon. The
  origin is bbox.min minus that border, so world coordinates equal the JSON's metres. HouseExpo
  defines no start, so the world has none (the simulator samples a random free start).

Every world written is validated with explore._core.load_world when the bindings are built.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, UnidentifiedImageError

from explore.world_io import FREE_PIXEL, OCCUPIED_PIXEL, write_world

FORMATS = ("dungeon", "houseexpo")

# DungeonMaps constants of the original code (Chen et al., DRL_robot_exploration).
DUNGEON_GRAY_WEIGHTS = (0.2125, 0.7154, 0.0721)  # skimage.color.rgb2gray
DUNGEON_FREE_ABOVE = 150
DUNGEON_START_GRAY = 208
DUNGEON_START_INDEX = 127

# HouseExpo / PseudoSLAM jsonReader.
HOUSEEXPO_BORDER_PAD = 1
HOUSEEXPO_SUPERSAMPLE = 4  # sub-cells per cell side when drawing the polygon


class MapImportError(Exception):
    """A source map that cannot be converted; str() names the file and the problem."""


@dataclass
class ImportedMap:
    """A converted map, ready for write_world."""

    image: np.ndarray  # uint8, row 0 = max y, FREE_PIXEL / OCCUPIED_PIXEL
    origin_xy_m: tuple[float, float]
    start_poses: list[tuple[float, float, float]] = field(default_factory=list)
    comment: str = ""

    @property
    def free_cells(self) -> int:
        """Number of free pixels."""
        return int(np.count_nonzero(self.image == FREE_PIXEL))


def _fail(path: Path, problem: str) -> MapImportError:
    return MapImportError(f"{path}: {problem}")


def _check_file(path: Path) -> None:
    if not path.exists():
        raise _fail(path, "no such file")
    if not path.is_file():
        raise _fail(path, "not a regular file")


def dungeon_gray(image: Image.Image) -> np.ndarray:
    """Integer gray levels as `(skimage.io.imread(f, as_gray=1) * 255).astype(int)` gives them.

    Colour images go through rgb2gray's luminance weights; an alpha channel is blended onto white
    first (skimage's rgba2rgb), which changes nothing for the opaque DungeonMaps.
    """
    if image.mode == "L":
        return np.asarray(image, dtype=int)
    rgba = np.asarray(image.convert("RGBA"), dtype=np.float64) / 255.0
    alpha = rgba[..., 3:4]
    rgb = rgba[..., :3] * alpha + (1.0 - alpha)
    gray = rgb @ np.asarray(DUNGEON_GRAY_WEIGHTS)
    return (gray * 255).astype(int)


def load_dungeon(path: Path, resolution_m: float) -> ImportedMap:
    """Converts a DungeonMaps PNG; raises MapImportError for anything unusable."""
    _check_file(path)
    try:
        with Image.open(path) as im:
            if im.format != "PNG":
                raise _fail(path, f"not a PNG image (found {im.format})")
            gray = dungeon_gray(im)
    except UnidentifiedImageError:
        raise _fail(path, "not a PNG image (cannot decode it)") from None
    except (OSError, SyntaxError, ValueError) as e:  # PIL's decode errors for broken files
        raise _fail(path, f"cannot read image: {e}") from None
    height, width = gray.shape
    free = gray > DUNGEON_FREE_ABOVE  # includes the start block (gray 208)
    if not free.any():
        raise _fail(path, f"no free space (no pixel with gray > {DUNGEON_FREE_ABOVE})")
    rows, cols = np.nonzero(gray == DUNGEON_START_GRAY)
    if rows.size <= DUNGEON_START_INDEX:
        raise _fail(
            path,
            f"no robot start block: expected a 16x16 block of gray {DUNGEON_START_GRAY} "
            f"(RGB 255,216,0), found {rows.size} such pixels",
        )
    row, col = int(rows[DUNGEON_START_INDEX]), int(cols[DUNGEON_START_INDEX])
    image = np.where(free, FREE_PIXEL, OCCUPIED_PIXEL).astype(np.uint8)
    # Pixel (col, row) covers x in [col, col + 1) * res, y in [H - 1 - row, H - row) * res.
    start = ((col + 0.5) * resolution_m, (height - row - 0.5) * resolution_m, 0.0)
    comment = (
        f"Imported by import_map from DungeonMaps {path.name}: {width}x{height} px at\n"
        f"{resolution_m:g} m/px (the source has no metric scale). Free = gray > "
        f"{DUNGEON_FREE_ABOVE};\nstart = pixel (x={col}, y={row}) of the yellow block, yaw 0."
    )
    return ImportedMap(image, (0.0, 0.0), [start], comment)


def _read_houseexpo(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(verts [N, 2], bbox min, bbox max) of a HouseExpo JSON, all in metres."""
    _check_file(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise _fail(path, "not a HouseExpo JSON (not UTF-8 text)") from None
    except json.JSONDecodeError as e:
        raise _fail(path, f"not a HouseExpo JSON (bad JSON: {e})") from None
    if not isinstance(doc, dict) or "verts" not in doc:
        raise _fail(path, "not a HouseExpo JSON (no 'verts' polygon)")
    try:
        verts = np.asarray(doc["verts"], dtype=np.float64)
    except (TypeError, ValueError):
        raise _fail(path, "'verts' must be a list of [x, y] numbers") from None
    if verts.ndim != 2 or verts.shape[1] != 2 or verts.shape[0] < 3:
        raise _fail(path, "'verts' must hold at least 3 [x, y] points")
    if not np.isfinite(verts).all():
        raise _fail(path, "'verts' holds a non-finite coordinate")
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    bbox = doc.get("bbox")
    if bbox is not None:
        try:
            lo = np.minimum(lo, np.asarray(bbox["min"], dtype=np.float64).reshape(2))
            hi = np.maximum(hi, np.asarray(bbox["max"], dtype=np.float64).reshape(2))
        except (KeyError, TypeError, ValueError):
            raise _fail(path, "'bbox' must be {min: [x, y], max: [x, y]}") from None
    return verts, lo, hi


def polygon_area(verts: np.ndarray) -> float:
    """Area of a simple polygon (shoelace formula), in the square of its units."""
    x, y = verts[:, 0], verts[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def load_houseexpo(path: Path, resolution_m: float) -> ImportedMap:
    """Rasterizes a HouseExpo JSON; raises MapImportError for anything unusable."""
    verts, lo, hi = _read_houseexpo(path)
    pad = HOUSEEXPO_BORDER_PAD
    # Round before ceil so a bbox that is a whole number of cells does not gain one.
    inner = np.ceil(np.round((hi - lo) / resolution_m, 6)).astype(int)
    width, height = (int(v) + 2 * pad for v in np.maximum(inner, 1))
    origin = (float(lo[0]) - pad * resolution_m, float(lo[1]) - pad * resolution_m)
    top = origin[1] + height * resolution_m
    # Drawn SUPERSAMPLE times finer, a cell is free when more than half of its sub-cells are: PIL
    # also fills the pixels the outline touches, which at full scale would add half a cell along
    # every wall. PIL puts sub-pixel (i, j)'s centre at integer coordinates (i, j).
    k = HOUSEEXPO_SUPERSAMPLE
    px = (verts[:, 0] - origin[0]) / resolution_m * k - 0.5
    py = (top - verts[:, 1]) / resolution_m * k - 0.5
    canvas = Image.new("1", (width * k, height * k), 0)
    ImageDraw.Draw(canvas).polygon(list(zip(px.tolist(), py.tolist(), strict=True)), fill=1)
    sub = np.asarray(canvas, dtype=np.uint8).reshape(height, k, width, k).sum(axis=(1, 3))
    image = np.where(2 * sub > k * k, FREE_PIXEL, OCCUPIED_PIXEL).astype(np.uint8)
    # The occupied border stays occupied even where a vertex lies on the bbox.
    image[:pad, :] = OCCUPIED_PIXEL
    image[-pad:, :] = OCCUPIED_PIXEL
    image[:, :pad] = OCCUPIED_PIXEL
    image[:, -pad:] = OCCUPIED_PIXEL
    if not (image == FREE_PIXEL).any():
        raise _fail(path, f"no free space: the 'verts' polygon covers no cell at {resolution_m} m")
    comment = (
        f"Imported by import_map from HouseExpo {path.name}: polygon of {len(verts)} vertices,\n"
        f"{polygon_area(verts):.2f} m^2, drawn at {resolution_m:g} m/px with a {pad}-pixel "
        "occupied border;\nworld coordinates are the JSON's metres. No start pose "
        "(random free start)."
    )
    return ImportedMap(image, origin, [], comment)


LOADERS = {"dungeon": load_dungeon, "houseexpo": load_houseexpo}


def _validate(yaml_path: Path, expected_free: int) -> bool:
    """Loads the written world with the C++ validator; False when the bindings are not built."""
    try:
        from explore import _core
    except ImportError:
        return False
    try:
        world = _core.load_world(str(yaml_path))
    except ValueError as e:
        raise MapImportError(f"written world refused by load_world: {e}") from None
    loaded_free = int(np.count_nonzero(np.asarray(world.map.cells) == 0))
    if loaded_free != expected_free:
        raise MapImportError(
            f"{yaml_path}: load_world reads {loaded_free} free cells, {expected_free} were written"
        )
    return True


def convert(
    path: Path, fmt: str, resolution_m: float, out_dir: Path, completion_ratio: float = 0.95
) -> dict:
    """Converts one map into out_dir/<stem>.yaml + .png; returns its --json record."""
    imported = LOADERS[fmt](path, resolution_m)
    height, width = imported.image.shape
    try:
        yaml_path = write_world(
            out_dir,
            path.stem,
            imported.image,
            resolution_m,
            imported.origin_xy_m,
            start_poses=imported.start_poses,
            completion_ratio=completion_ratio,
            comment=imported.comment,
        )
    except OSError as e:
        raise _fail(path, f"cannot write its world into {out_dir}: {e}") from None
    try:
        validated = _validate(yaml_path, imported.free_cells)
    except MapImportError as e:
        raise _fail(path, str(e)) from None
    start = imported.start_poses[0] if imported.start_poses else None
    return {
        "source": str(path),
        "world": str(yaml_path),
        "width": int(width),
        "height": int(height),
        "free_cells": imported.free_cells,
        "start": [round(float(v), 4) for v in start] if start else None,
        "validated": validated,
    }


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the process exit status (1 if any map failed)."""
    parser = argparse.ArgumentParser(
        prog="import_map", description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--format", required=True, choices=FORMATS, help="source map format")
    parser.add_argument(
        "--resolution", required=True, type=float, help="metres per cell of the world (e.g. 0.1)"
    )
    parser.add_argument("--out", required=True, type=Path, help="output folder for the worlds")
    parser.add_argument("--json", type=Path, help="also write a summary of the worlds here")
    parser.add_argument(
        "--completion-ratio",
        type=float,
        default=0.95,
        help="exploration rate that ends an episode (default 0.95)",
    )
    parser.add_argument("files", nargs="+", type=Path, help="source maps")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.resolution) and args.resolution > 0.0):
        parser.error(f"--resolution must be a positive number of metres, not {args.resolution}")
    if not 0.0 < args.completion_ratio <= 1.0:
        parser.error("--completion-ratio must lie in (0, 1]")

    records: list[dict] = []
    failures = 0
    written: dict[str, Path] = {}
    unvalidated = False
    for path in args.files:
        try:
            if path.stem in written:
                raise _fail(path, f"same output name as {written[path.stem]}; rename one of them")
            rec = convert(path, args.format, args.resolution, args.out, args.completion_ratio)
        except MapImportError as e:
            print(f"import_map: error: {e}", file=sys.stderr)
            failures += 1
            continue
        written[path.stem] = path
        unvalidated |= not rec.pop("validated")
        records.append(rec)
        start = rec["start"]
        where = f"start ({start[0]:g}, {start[1]:g}, {start[2]:g})" if start else "random start"
        print(
            f"{path} -> {rec['world']}: {rec['width']}x{rec['height']} cells at "
            f"{args.resolution:g} m, {rec['free_cells']} free, {where}"
        )
    if unvalidated:
        print("import_map: explore._core is not built; worlds were not validated", file=sys.stderr)
    if args.json is not None:
        try:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(records, indent=2) + "\n")
        except OSError as e:
            print(f"import_map: error: {args.json}: cannot write: {e}", file=sys.stderr)
            return 1
    if failures:
        print(f"import_map: {failures} of {len(args.files)} map(s) failed", file=sys.stderr)
        return 1
    return 0
