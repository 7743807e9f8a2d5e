"""Learns the utility frontier policy's weights by policy search on the grid model.

    policy_search --worlds DIR_OR_GEN --generations 12 --population 12 --jobs 2 \\
        --out models/utility_frontier.json [--nav_set explored_goal_radius_m=0.4]

The policy (`explore.policies.UtilityFrontierPolicy`) drives to the frontier baseline's
candidates, ranked by a linear score of their features (UTILITY_FEATURES). The cross-entropy
method (Rubinstein 1999) searches the weights: each generation samples a population around the
mean, runs every candidate through `evaluate`'s episode loop on the grid backend
(`explore.gridsim`) over all training worlds, and refits the mean and spread to the elite. The
objective is the total path length, an episode that ends below the completion ratio counted
as the whole path budget. The score's scale does not change the ranking, so the path weight
stays 1. The mean itself is one of each generation's candidates, and the best candidate
evaluated so far is the result.

The output is the policy's model file (`evaluate --policy utility --checkpoint OUT`): the
options with the weights, the command, the worlds, the wall time and every generation's
scores. It is rewritten after each generation; --resume continues from it.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np

from explore import config
from explore.policies import UTILITY_FEATURES, UtilityFrontierPolicy, UtilityOptions

# A typical magnitude of each feature: the search samples weight x scale, so one spread fits
# every feature [the feature's unit].
FEATURE_SCALES = (1.0, 3.0, 6.0, 6.0, 1.0, 3.0, 1.0, 1.0)
PATH = UTILITY_FEATURES.index("path_m")


@dataclass
class Protocol:
    """How each training episode runs (evaluate's options of the same names)."""

    step_limit: int = 128
    path_limit_m: float = 1000.0
    until: float = 0.95
    start_mode: str = ""
    episodes: int = 1
    seed: int = 0
    settings: tuple = ()  # --set
    nav_settings: tuple = ()  # --nav_set


_worker: dict[str, Any] = {}


def _init_worker(protocol: Protocol) -> None:
    from explore.tools.evaluate import evaluation_config

    cfg_path = config.CONFIG_DIR / "agent.yaml"
    _worker.update(
        protocol=protocol,
        cfg=evaluation_config(cfg_path, dict(protocol.settings), protocol.until),
        options=config.load_env_options(nav_settings=list(protocol.nav_settings)),
    )


def _episodes(job: tuple[str, tuple[float, ...]]) -> list[tuple[float, bool]]:
    """(path length [m], success) of each episode of one world with one weight vector."""
    from explore.exploration import Episode
    from explore.tools.evaluate import in_process_backends, run_episode

    world, weights = job
    p: Protocol = _worker["protocol"]
    policy = UtilityFrontierPolicy(UtilityOptions(weights=tuple(weights)))
    out = []
    for backend in in_process_backends(
        world, p.episodes, p.seed, p.start_mode, _worker["options"], kind="grid"
    ):
        r = run_episode(Episode(_worker["cfg"], backend), policy, p.step_limit, p.path_limit_m)
        out.append((r["path_length_m"], bool(r["success"])))
    return out


def objective(episodes: list[tuple[float, bool]], path_limit_m: float) -> float:
    """Total path [m], an incomplete episode counted as the whole budget."""
    return float(sum(length if ok else max(length, path_limit_m) for length, ok in episodes))


def cem_refit(
    samples: np.ndarray, scores: np.ndarray, n_elite: int, min_std: float
) -> tuple[np.ndarray, np.ndarray]:
    """The mean and spread of the n_elite lowest-scoring samples [P, D]; no spread below
    min_std, except in coordinates every sample shares (held fixed)."""
    elite = samples[np.argsort(scores, kind="stable")[:n_elite]]
    spread = np.where(np.ptp(samples, 0) > 0, np.maximum(elite.std(0), min_std), 0.0)
    return elite.mean(0), spread


def weights_of(u: np.ndarray) -> tuple[float, ...]:
    return tuple(float(x) for x in u / np.asarray(FEATURE_SCALES))


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="policy_search",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--worlds", nargs="+", required=True, help="training worlds (as evaluate)")
    p.add_argument("--out", type=Path, required=True, help="the model file written")
    p.add_argument("--generations", type=int, default=12)
    p.add_argument("--population", type=int, default=12, help="candidates per generation")
    p.add_argument("--elite", type=int, default=4, help="candidates the next mean is fit to")
    p.add_argument("--init_std", type=float, default=0.5, help="first spread (x feature scale)")
    p.add_argument("--min_std", type=float, default=0.05, help="least spread (x feature scale)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes")
    p.add_argument("--resume", action="store_true", help="continue the search in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    defaults = Protocol()
    for name in ("step_limit", "path_limit_m", "until", "start_mode", "episodes", "seed"):
        v = getattr(defaults, name)
        p.add_argument(f"--{name}", type=type(v), default=v, help=f"as evaluate's (default {v})")
    from explore.decision.config import add_settings_argument

    add_settings_argument(p, "as evaluate's")
    config.add_nav_settings_argument(p)
    return p


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    args = build_parser().parse_args(argv)
    if args.elite < 1 or args.population <= args.elite:
        print("policy_search: need 1 <= --elite < --population", file=sys.stderr)
        return 2
    worlds = [str(p) for w in args.worlds for p in config.resolve_worlds(w)]
    if not worlds:
        print("policy_search: no worlds", file=sys.stderr)
        return 2
    protocol = Protocol(
        args.step_limit,
        args.path_limit_m,
        args.until,
        args.start_mode,
        args.episodes,
        args.seed,
        tuple(args.set),
        tuple(args.nav_set),
    )
    dim = len(UTILITY_FEATURES)
    start = np.asarray(UtilityOptions().weights) * np.asarray(FEATURE_SCALES)
    start[PATH], start[UTILITY_FEATURES.index("distance_m")] = 1.0, 0.0  # the path sets the scale
    state: dict[str, Any] = {
        "mean": start.tolist(),
        "std": np.where(np.arange(dim) == PATH, 0.0, args.init_std).tolist(),
        "rng": np.random.default_rng(args.seed).bit_generator.state,
        "history": [],
        "best": None,
        "wall_time_s": 0.0,
    }
    if args.resume:
        try:
            state = json.loads(args.out.read_text())["search"]
        except (OSError, ValueError, KeyError) as e:
            print(f"policy_search: cannot resume from {args.out}: {e}", file=sys.stderr)
            return 2
    rng = np.random.default_rng()
    rng.bit_generator.state = state["rng"]
    command = "rosrun explore policy_search " + shlex.join(
        argv if argv is not None else sys.argv[1:]
    )
    with (
        Pool(args.jobs, _init_worker, (protocol,)) as pool,
        tqdm(
            total=args.generations, initial=len(state["history"]), disable=args.quiet, unit="gen"
        ) as bar,
    ):
        while len(state["history"]) < args.generations:
            t0 = time.perf_counter()
            mean, std = np.asarray(state["mean"]), np.asarray(state["std"])
            samples = np.vstack(
                [mean, mean + std * rng.standard_normal((args.population - 1, dim))]
            )
            jobs = [(w, weights_of(u)) for u in samples for w in worlds]
            results = pool.map(_episodes, jobs)
            n = len(worlds)
            scores = np.array(
                [
                    objective(
                        [e for r in results[i * n : (i + 1) * n] for e in r], args.path_limit_m
                    )
                    for i in range(len(samples))
                ]
            )
            i_best = int(np.argmin(scores))
            if state["best"] is None or scores[i_best] < state["best"]["objective_m"]:
                state["best"] = {
                    "objective_m": float(scores[i_best]),
                    "weights": weights_of(samples[i_best]),
                    "generation": len(state["history"]),
                }
            new_mean, new_std = cem_refit(samples, scores, args.elite, args.min_std)
            state["history"].append(
                {
                    "mean_objective_m": float(scores[0]),
                    "best_objective_m": float(scores[i_best]),
                    "population_median_m": float(np.median(scores)),
                    "mean_weights": weights_of(mean),
                }
            )
            state.update(mean=new_mean.tolist(), std=new_std.tolist())
            state["rng"] = rng.bit_generator.state
            state["wall_time_s"] += time.perf_counter() - t0
            write_model(args.out, state, worlds, protocol, command)
            bar.set_postfix(best=f"{state['best']['objective_m']:.0f} m")
            bar.update(1)
    print(json.dumps({"best": state["best"], "out": str(args.out)}, indent=2))
    return 0


def write_model(
    out: Path, state: dict, worlds: list[str], protocol: Protocol, command: str
) -> None:
    options = asdict(UtilityOptions(weights=tuple(state["best"]["weights"])))
    model = {
        "policy": UtilityFrontierPolicy.name,
        "options": options,
        "features": list(UTILITY_FEATURES),
        "command": command,
        "train_worlds": [Path(w).stem for w in worlds],
        "protocol": asdict(protocol),
        "search": state,
    }
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(model, indent=2) + "\n")
    tmp.replace(out)  # a run stopped mid-write keeps the last generation's file
