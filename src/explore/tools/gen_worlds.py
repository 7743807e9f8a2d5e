"""Procedural training and test buildings (explore.world_gen) as world YAML + PNG.

    gen_worlds --seeds 0:100 --out worlds/generated/train          # training seeds
    gen_worlds --seeds 10000:10020 --out worlds/generated/test     # held out
    gen_worlds --seeds 7 --width_m 20 --height_m 15 --out /tmp/w   # any size

Seeds 0-9999 are for training, 10000 and above are held out (explore.world_gen.TEST_SEEDS).
Each world is gen_<seed>.yaml with its own start pose; `start_mode random` draws others.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import fields
from pathlib import Path

from explore.world_gen import GenOptions, generate
from explore.world_io import write_world


def seeds_of(text: str) -> list[int]:
    """'7', '0:100' (half-open) or '1,5,9'."""
    out: list[int] = []
    for part in text.split(","):
        if ":" in part:
            a, b = part.split(":")
            out += range(int(a), int(b))
        else:
            out.append(int(part))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="gen_worlds", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seeds", required=True, help="'7', '0:100' or '1,5,9'")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--completion_ratio", type=float, default=0.95)
    defaults = GenOptions()
    for f in fields(GenOptions):
        if f.name != "seed":
            p.add_argument(f"--{f.name}", type=float, default=getattr(defaults, f.name))
    args = p.parse_args(argv)
    try:
        seeds = seeds_of(args.seeds)
        for seed in seeds:
            kw = {f.name: getattr(args, f.name) for f in fields(GenOptions) if f.name != "seed"}
            o = GenOptions(seed=seed, **kw)
            image, origin, start = generate(o)
            path = write_world(
                args.out,
                f"gen_{seed}",
                image,
                o.resolution_m,
                origin,
                start_poses=[start],
                completion_ratio=args.completion_ratio,
                comment=f"explore.world_gen seed {seed}: {o.width_m:g} x {o.height_m:g} m",
            )
            print(f"wrote {path}")
    except (ValueError, RuntimeError) as e:
        print(f"gen_worlds: {e}", file=sys.stderr)
        return 2
    return 0
