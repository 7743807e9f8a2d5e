"""How much shorter exploration could be: the frontier baseline against its lookahead.

    lookahead --worlds DIR_OR_GEN --k 4 --explored_goal_radius_m 0.4 --json out.json --md out.md

On the grid model of explore.gridsim, per world: the baseline (explore_lite's frontier choice)
and the lookahead policy, which at each decision tries the baseline's best k frontiers, follows
the baseline to the end after each (on the ground truth), and drives to the one that ends
soonest. The ratio of the totals bounds what a policy picking among those frontiers could save
on these worlds; a learned policy can only estimate what the lookahead reads off the truth.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path

from explore import config
from explore.gridsim import (
    GridExploration,
    GridSimOptions,
    run_greedy,
    run_lookahead,
)
from explore.policies import FrontierPolicy


def episode_row(sim: GridExploration) -> dict:
    return {
        "path_length_m": round(sim.path_m, 3),
        "rho": round(sim.rho(), 4),
        "decisions": sim.decisions,
        "completed": sim.rho() >= sim.o.completion_ratio,
    }


def markdown(per_world: dict, totals: dict, options: GridSimOptions, k: int) -> str:
    lines = [
        "# Frontier baseline against its lookahead (explore.gridsim)",
        "",
        f"k = {k}; grid model options: {asdict(options)}",
        "",
        "| | total path [m] | ratio | completed | shorter on |",
        "|---|---|---|---|---|",
    ]
    n = len(per_world)
    shorter = sum(
        r["lookahead"]["path_length_m"] < r["baseline"]["path_length_m"] - 1e-6
        for r in per_world.values()
    )
    for name in ("baseline", "lookahead"):
        done = sum(r[name]["completed"] for r in per_world.values())
        ratio = totals[name] / totals["baseline"] if totals["baseline"] else float("nan")
        extra = f"{shorter} of {n}" if name == "lookahead" else ""
        lines.append(f"| {name} | {totals[name]:.1f} | {ratio:.3f} | {done} of {n} | {extra} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="lookahead", description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--worlds", required=True, help="a world, a folder of worlds or gen:A:B")
    parser.add_argument("--k", type=int, default=4, help="frontiers tried per decision (4)")
    parser.add_argument(
        "--explored_goal_radius_m",
        type=float,
        default=0.0,
        help="end a goal once explored, as nav.yaml's rule (0: drive it to its end)",
    )
    parser.add_argument("--resolution_m", type=float, default=GridSimOptions.resolution_m)
    parser.add_argument("--json", type=Path, help="per-world results")
    parser.add_argument("--md", type=Path, help="summary table")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.k < 1:
        parser.error("--k must be at least 1")
    from tqdm import tqdm

    options = GridSimOptions(
        resolution_m=args.resolution_m, explored_goal_radius_m=args.explored_goal_radius_m
    )
    worlds = list(config.resolve_worlds(args.worlds))
    per_world: dict[str, dict] = {}
    totals = {"baseline": 0.0, "lookahead": 0.0}
    for world in tqdm(worlds, disable=args.quiet, unit="world"):
        world = Path(world)
        row = {}
        try:
            row["baseline"] = episode_row(
                run_greedy(GridExploration(world, options), FrontierPolicy())
            )
            row["lookahead"] = episode_row(
                run_lookahead(GridExploration(world, options), FrontierPolicy(), args.k)
            )
        except ValueError as e:
            print(f"lookahead: {world}: {e}", file=sys.stderr)
            return 1
        per_world[world.stem] = row
        for name in totals:
            totals[name] += row[name]["path_length_m"]
    text = markdown(per_world, totals, options, args.k)
    print(text)
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "k": args.k,
                    "options": asdict(options),
                    "totals_m": totals,
                    "per_world": per_world,
                },
                indent=1,
            )
        )
    if args.md:
        args.md.write_text(text)
    return 0
