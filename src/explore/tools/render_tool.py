"""Pictures from worlds and run folders.

    render world WORLD --out world.png          a world's ground truth and start poses
    render curves RUN_DIR --out curves.png      return, rho and loss against decisions
                                                (thesis figures 4.13-4.14), and a table of
                                                their means per --window episodes
Episode maps with trajectory and goals are written by training runs (run_dir/episodes/) and
by `evaluate --plots`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from explore import config, render


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="render", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="what", required=True)
    w = sub.add_parser("world")
    w.add_argument("world")
    w.add_argument("--out", type=Path, required=True)
    c = sub.add_parser("curves")
    c.add_argument("run_dir", type=Path)
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--window", type=int, default=100, help="episodes per mean")
    args = p.parse_args(argv)
    try:
        if args.what == "world":
            render.render_world(config.resolve_world(args.world), args.out)
        else:
            bins = render.training_curves(args.run_dir, args.out, args.window)
            print("| episodes | mean return | mean rho | mean loss |\n|---|---|---|---|")
            for i, n in enumerate(bins["episodes"]):
                cells = [bins[k][i] for k in ("return", "rho", "loss")]
                print(
                    f"| {n} | " + " | ".join("-" if v is None else f"{v:.3f}" for v in cells) + " |"
                )
    except (OSError, ValueError) as e:
        print(f"render: {e}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}")
    return 0
