"""Draws the shipped wall worlds (explore.world_specs) into worlds/ as PNG + YAML."""

from __future__ import annotations

import argparse
from pathlib import Path

from explore import world_specs
from explore.world_io import write_wall_world

DEFAULT_OUT = Path(__file__).resolve().parents[3] / "worlds"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (worlds/)")
    parser.add_argument("names", nargs="*", help="worlds to draw (default: all)")
    args = parser.parse_args(argv)
    specs = world_specs.ALL_WORLDS
    if args.names:
        known = {s.name: s for s in specs}
        unknown = [n for n in args.names if n not in known]
        if unknown:
            parser.error(f"unknown world(s) {unknown}; known: {sorted(known)}")
        specs = [known[n] for n in args.names]
    for spec in specs:
        path = write_wall_world(spec, args.out)
        print(f"wrote {path}")
    return 0
