"""Evaluate exploration policies on worlds, in the shape of thesis tables 4.1-4.3.

    evaluate --worlds simple complex --policy frontier --episodes 20 --seed 0 \\
             [--backend core|ros|grid] [--checkpoint FILE] --json out.json --markdown out.md \\
             [--plots DIR] [--start_mode random]

Each policy runs from N seeded random start poses per world (the simulator's random start, seed
S * 1000 + episode; --start_mode '' uses the world's own start, as DungeonMaps define one)
with the same budget for every policy: --step_limit decisions and
--path_limit_m metres driven. An episode ends when rho exceeds the world's completion ratio
(agent.yaml, else the world's; --until 1.0 explores until the policy stops), when the policy
has nothing left to do (no frontier, no valid target), or at a budget. Failed decisions do not
end an evaluation episode (a baseline blacklists and goes on; the agent just loses the step).

Reported per world and overall, mean and variance (population) over episodes: exploration rate
rho (known free / reachable ground-truth free area), path cost S = k1 L + k2 R, efficiency
eta = entropy reduction [nat m^2] / S (thesis 4.3.2); success rate (rho reached the completion
ratio), decisions, collisions (bumper contacts), path length [m] and wall time [s].
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from explore import config
from explore.decision import load_agent_config
from explore.decision.config import add_settings_argument
from explore.exploration import Episode

# Thesis tables 4.1-4.3 (mean, variance). Table 4.1 prints its two rows' labels swapped; the
# values are read as mean = first row. The thesis's units of S and eta are not stated (its eta
# is in the thousands: likely entropy in cells rather than nat m^2), so only rho compares directly.
THESIS = {
    "4.1 simple training map": {
        "worlds": ["simple"],
        "D3QN PER (thesis)": {
            "rho": (0.921, 0.0357),
            "S": (3.419, 3.9441),
            "eta": (1634.39, 142.4689),
        },
        "boundary based (thesis)": {
            "rho": (0.938, 0.0127),
            "S": (2.813, 0.5733),
            "eta": (1535.51, 80.2736),
        },
    },
    "4.2 complex training map": {
        "worlds": ["complex"],
        "D3QN PER (thesis)": {
            "rho": (0.909, 0.0610),
            "S": (16.419, 6.2620),
            "eta": (1124.39, 330.8614),
        },
        "boundary based (thesis)": {
            "rho": (0.921, 0.0192),
            "S": (14.813, 2.5733),
            "eta": (926.98, 180.2736),
        },
    },
    "4.3 test map": {
        "worlds": None,  # every other world
        "D3QN PER (thesis)": {
            "rho": (0.849, 0.0312),
            "S": (21.274, 5.9253),
            "eta": (694.93, 284.8621),
        },
        "boundary based (thesis)": {
            "rho": (0.917, 0.0120),
            "S": (19.823, 2.1373),
            "eta": (913.21, 190.2810),
        },
    },
}


def make_policy(
    name: str, seed: int, checkpoint: Path | None, cfg, settings: dict[str, Any] | None = None
):
    """A baseline by name, or the d3qn agent of a checkpoint (default: the shipped generalist),
    configured by the checkpoint with the host's explicit settings (--set) on top."""
    from explore import policies

    if name in policies.BASELINES:
        return policies.make_baseline(name, seed)
    if name == "utility":
        return policies.load_utility_policy(checkpoint or config.SHIPPED_UTILITY)
    if name == "d3qn":
        from explore.decision import D3QNAgent, checkpoint_overrides, load_checkpoint, state_shape
        from explore.decision.config import with_overrides
        from explore.exploration import n_actions

        checkpoint = checkpoint or config.SHIPPED_POLICY  # the shipped generalist
        # The network it was made for, acting as it learnt to, unless explicitly set.
        cfg = with_overrides(cfg, checkpoint_overrides(checkpoint) | dict(settings or {}))
        agent = D3QNAgent(cfg, n_actions(cfg), state_shape(cfg), seed=seed)
        load_checkpoint(checkpoint, agent, resume=False)
        return policies.AgentPolicy(agent)
    raise ValueError(f"unknown policy '{name}' (frontier, nearest, random, utility, d3qn)")


def evaluation_config(agent_config: Path, settings: dict[str, Any], until: float | None):
    """The host's agent configuration for evaluation episodes: agent_config with settings (--set)
    on top; a failure does not end the episode; until (if given) the rho that ends every
    world's episode."""
    cfg = load_agent_config(agent_config, **settings)
    cfg = replace(cfg, reward=replace(cfg.reward, end_on_failure=False))
    if until is not None:
        cfg.episode.completion_ratio = {}
        cfg.episode.default_completion_ratio = until
    return cfg


def episode_config(policy, cfg):
    """The configuration episodes run with: an agent's own (the window, masks and targets it
    acts with, as make_policy set them up), else the host's."""
    agent = getattr(policy, "agent", None)
    return agent.cfg if agent is not None else cfg


def run_episode(
    episode: Episode,
    policy,
    step_limit: int,
    path_limit_m: float,
    on_goal: Callable[[Episode, tuple[float, float, float]], None] | None = None,
) -> dict[str, Any]:
    """One evaluation episode; its metrics and the coverage curve [(path length, rho)].
    on_goal(episode, goal) runs before each goal is sent (renders take their frames there)."""
    wall0 = time.perf_counter()
    policy.reset()
    episode.start()
    rho0 = episode.rho()
    curve = [(0.0, rho0)]
    collisions = 0
    info: dict[str, Any] = {"rho": rho0, "path_cost": 0.0, "efficiency": 0.0, "path_length_m": 0.0}
    ended = "budget"
    for _ in range(step_limit):
        goal = policy.goal(episode)
        if goal is None:
            ended = "policy_done"
            break
        if on_goal is not None:
            on_goal(episode, goal)
        _, result, info = episode.step_to(goal)
        policy.feedback(goal, info)
        collisions += int(info["collision"])
        curve.append((info["path_length_m"], info["rho"]))
        if result.outcome == "completed":
            ended = "completed"
            break
        if info["path_length_m"] >= path_limit_m:
            break
    return {
        "rho": info["rho"],
        "path_cost": info["path_cost"],
        "efficiency": info["efficiency"],
        "path_length_m": info["path_length_m"],
        "decisions": episode.t,
        "collisions": collisions,
        "success": bool(info["rho"] is not None and info["rho"] > episode.rho_done),
        "ended": ended,
        "wall_time_s": time.perf_counter() - wall0,
        "curve": curve,
    }


def summarize(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    def stat(key: str) -> dict[str, float]:
        v = np.array([e[key] for e in episodes], np.float64)
        return {"mean": float(v.mean()), "var": float(v.var())}

    return {
        "exploration_rate": stat("rho"),
        "path_cost": stat("path_cost"),
        "efficiency": stat("efficiency"),
        "path_length_m": stat("path_length_m"),
        "decisions": stat("decisions"),
        "success_rate": float(np.mean([e["success"] for e in episodes])),
        "collisions": int(sum(e["collisions"] for e in episodes)),
        "wall_time_s": float(sum(e["wall_time_s"] for e in episodes)),
        "episodes": len(episodes),
    }


def in_process_backends(
    world: str, n: int, seed: int, start_mode: str = "random", options=None, kind: str = "core"
):
    """n in-process backends of one world: the core (options: ExploreEnvOptions) or the grid
    model (explore.gridsim, with the navigator's explored_goal_radius_m of options)."""
    from explore.env import CoreBackend

    for i in range(n):
        if kind == "grid":
            from explore.gridsim import GridBackend, GridSimOptions

            grid = GridSimOptions.from_env_options(options)
            yield GridBackend(world, grid, start_mode=start_mode, seed=seed * 1000 + i)
        else:
            yield CoreBackend(world, start_mode=start_mode, seed=seed * 1000 + i, options=options)


def evaluate_core(args, world: str, cfg, policy, progress, options=None) -> list[dict[str, Any]]:
    out = []
    backends = in_process_backends(
        world, args.episodes, args.seed, args.start_mode, options, kind=args.backend
    )
    for backend in backends:
        episode = Episode(cfg, backend)
        out.append(run_episode(episode, policy, args.step_limit, args.path_limit_m))
        if args.plots and len(out) == 1:
            _render(episode, args.plots / f"{args.policy}_{Path(world).stem}.png", out[-1])
        progress.update(1)
    return out


def evaluate_ros(args, worlds: list[Path], cfg, policy, progress) -> dict[str, list]:
    """Every world through one ROS graph (simulator, SLAM, navigation in lockstep): the
    simulator switches worlds through its load_world service, the SLAM resets per episode."""
    import rospy

    from explore.nodes.decision import PARAMS, RosBackend
    from explore.rosgraph import launched

    launch = config.PACKAGE_DIR / "launch" / "sim_nav.launch"
    raw: dict[str, list] = {}
    with launched(launch, {"world_yaml": worlds[0], "map": "slam"}):
        rospy.init_node("evaluate", anonymous=True, disable_signals=True)
        params = {k: d for k, (d, _) in PARAMS.items()}
        params |= {
            "world": str(worlds[0]),
            "seed": args.seed * 1000,
            "start_mode": args.start_mode,
            "mode": "eval",
        }
        backend = RosBackend(params)
        for w in worlds:
            if w != worlds[0]:
                backend.load_world(w)
            out = raw[w.stem] = []
            for _ in range(args.episodes):
                episode = Episode(cfg, backend)
                out.append(run_episode(episode, policy, args.step_limit, args.path_limit_m))
                if args.plots and len(out) == 1:
                    _render(episode, args.plots / f"{args.policy}_ros_{w.stem}.png", out[-1])
                progress.update(1)
        rospy.signal_shutdown("done")
    return raw


def _render(episode: Episode, path: Path, result: dict[str, Any]) -> None:
    """The final map of an episode with its trajectory and goals (thesis figure 4.22 style)."""
    from explore.render import render_episode

    title = (
        f"{path.stem}: rho {result['rho']:.3f}, {result['path_length_m']:.1f} m, "
        f"{result['decisions']} decisions"
    )
    render_episode(path, episode.obs.map, episode.trajectory, episode.goals, title=title)


def thesis_tables(worlds: list[str]) -> list[tuple[str, dict[str, Any], list[str]]]:
    """(title, thesis rows, our worlds) of each thesis table that has worlds among ours: the
    training maps by name, table 4.3 every other world."""
    named = {w for t in THESIS.values() if t["worlds"] for w in t["worlds"]}
    out = []
    for title, table in THESIS.items():
        names = table["worlds"] or [w for w in worlds if w not in named]
        names = [w for w in names if w in worlds]
        if names:
            out.append((title, table, names))
    return out


def markdown(results: dict[str, Any], policy: str, args) -> str:
    lines = [
        f"# evaluate: policy `{policy}`, {args.episodes} episodes per world, seed {args.seed}, "
        f"backend {args.backend}",
        "",
        f"Budget per episode: {args.step_limit} decisions, {args.path_limit_m:g} m. "
        "Mean and variance over episodes; S = k1 L + k2 R (config/agent.yaml), "
        "eta = entropy reduction [nat m^2] / S. The thesis's S and eta use units it does not "
        "state, so compare rho directly and S, eta only in ranking.",
        "",
    ]
    worlds = list(results["per_world"])
    for title, table, names in thesis_tables(worlds):
        lines += [
            f"## Table {title}",
            "",
            "| method | world | | exploration rate | path cost S | efficiency eta | success |",
            "|---|---|---|---|---|---|---|",
        ]
        for w in names:
            r = results["per_world"][w]
            for row, key in (("mean", "mean"), ("variance", "var")):
                succ = f"{r['success_rate']:.2f}" if row == "mean" else ""
                lines.append(
                    f"| {policy} (ours) | {w} | {row} | {r['exploration_rate'][key]:.3f} | "
                    f"{r['path_cost'][key]:.3f} | {r['efficiency'][key]:.3f} | {succ} |"
                )
        for method in ("D3QN PER (thesis)", "boundary based (thesis)"):
            t = table[method]
            for row, i in (("mean", 0), ("variance", 1)):
                lines.append(
                    f"| {method} | | {row} | {t['rho'][i]:g} | {t['S'][i]:g} | {t['eta'][i]:g} | |"
                )
        lines.append("")
    lines += [
        "## Per world",
        "",
        "| world | episodes | rho mean | S mean | eta mean | path [m] | decisions | "
        "success | collisions | wall [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for w, r in list(results["per_world"].items()) + [("overall", results["overall"])]:
        lines.append(
            f"| {w} | {r['episodes']} | {r['exploration_rate']['mean']:.3f} | "
            f"{r['path_cost']['mean']:.2f} | {r['efficiency']['mean']:.2f} | "
            f"{r['path_length_m']['mean']:.1f} | {r['decisions']['mean']:.1f} | "
            f"{r['success_rate']:.2f} | {r['collisions']} | {r['wall_time_s']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def label(results: dict[str, Any]) -> str:
    """A result's name in comparisons: the checkpoint's file stem for d3qn, else the policy."""
    ckpt = results.get("checkpoint") or ""
    return Path(ckpt).stem if results["policy"] == "d3qn" and ckpt else results["policy"]


def compare_markdown(all_results: list[dict[str, Any]], baseline: str = "frontier") -> str:
    """Results of several evaluate runs side by side in the shape of thesis tables 4.1-4.3.

    S and eta are also given relative to the baseline policy's on the same world (S / S_base,
    eta / eta_base), and the thesis's rows relative to its boundary-based method: the thesis
    does not state its units, so these ratios are what compares. "vs thesis" marks, per column,
    whether a policy beats the thesis's D3QN-PER (rho higher, S ratio lower, eta ratio higher)."""
    base = next((r for r in all_results if r["policy"] == baseline), None)
    lines = [
        "# Policies compared (evaluate --compare)",
        "",
        "Mean (variance) over episodes. S/base and eta/base: relative to `"
        + baseline
        + "` on the same world; for the thesis's rows, relative to its boundary-based method.",
        "",
    ]
    worlds = [w for r in all_results for w in r["per_world"]]
    worlds = list(dict.fromkeys(worlds))
    for title, table, names in thesis_tables(worlds):
        thesis_d3qn, thesis_base = table["D3QN PER (thesis)"], table["boundary based (thesis)"]
        t_s = thesis_d3qn["S"][0] / thesis_base["S"][0]
        t_eta = thesis_d3qn["eta"][0] / thesis_base["eta"][0]
        lines += [
            f"## Table {title}",
            "",
            "| method | world | rho | S | S/base | eta | eta/base | success | vs thesis D3QN |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for w in names:
            b = base["per_world"].get(w) if base else None
            for r in all_results:
                if w not in r["per_world"]:
                    continue
                m = r["per_world"][w]
                rho, s_, eta = m["exploration_rate"], m["path_cost"], m["efficiency"]
                s_ratio = s_["mean"] / b["path_cost"]["mean"] if b else float("nan")
                e_ratio = eta["mean"] / b["efficiency"]["mean"] if b else float("nan")
                marks = [
                    ("rho", rho["mean"] > thesis_d3qn["rho"][0]),
                    ("S", s_ratio < t_s),
                    ("eta", e_ratio > t_eta),
                ]
                verdict = " ".join(f"{k} {'yes' if ok else 'no'}" for k, ok in marks)
                lines.append(
                    f"| {label(r)} | {w} | {rho['mean']:.3f} ({rho['var']:.4f}) | "
                    f"{s_['mean']:.2f} ({s_['var']:.2f}) | {s_ratio:.2f} | {eta['mean']:.3f} | "
                    f"{e_ratio:.2f} | {m['success_rate']:.2f} | {verdict} |"
                )
        for method, t in (
            ("D3QN PER (thesis)", thesis_d3qn),
            ("boundary based (thesis)", thesis_base),
        ):
            s_ratio = t["S"][0] / thesis_base["S"][0]
            e_ratio = t["eta"][0] / thesis_base["eta"][0]
            lines.append(
                f"| {method} | | {t['rho'][0]:g} ({t['rho'][1]:g}) | {t['S'][0]:g} | "
                f"{s_ratio:.2f} | {t['eta'][0]:g} | {e_ratio:.2f} | | |"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def plots(results: dict[str, Any], raw: dict[str, list], out_dir: Path, policy: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    worlds = list(raw)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
    for ax, (key, label) in zip(
        axes,
        (("rho", "exploration rate"), ("path_cost", "path cost S"), ("efficiency", "eta")),
        strict=True,
    ):
        ax.boxplot([[e[key] for e in raw[w]] for w in worlds], tick_labels=worlds)
        ax.set_title(label)
    fig.suptitle(f"{policy}: per-world distributions")
    fig.tight_layout()
    fig.savefig(out_dir / f"{policy}_boxplots.png", dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    for w in worlds:
        for i, e in enumerate(raw[w]):
            c = np.array(e["curve"], dtype=float)
            ax.plot(
                c[:, 0],
                c[:, 1],
                color=f"C{worlds.index(w)}",
                alpha=0.4,
                label=w if i == 0 else None,
            )
    ax.set_xlabel("path length [m]")
    ax.set_ylabel("exploration rate")
    ax.legend()
    ax.set_title(f"{policy}: coverage against path length")
    fig.tight_layout()
    fig.savefig(out_dir / f"{policy}_coverage.png", dpi=100)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="evaluate", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--worlds",
        nargs="+",
        help="world names, YAML paths, folders of worlds or gen:A:B (generated, seeds A..B-1)",
    )
    p.add_argument(
        "--compare",
        nargs="+",
        type=Path,
        metavar="RESULT_JSON",
        help="instead of evaluating: tabulate earlier --json results side by side (with "
        "--markdown), the frontier run as the baseline",
    )
    p.add_argument(
        "--policy",
        default="frontier",
        choices=("frontier", "nearest", "random", "utility", "d3qn"),
    )
    p.add_argument(
        "--checkpoint",
        type=Path,
        help="d3qn: the trained checkpoint (default: the shipped generalist, "
        "models/qmap_generalist.pt); utility: its policy_search model file (default "
        "models/utility_frontier.json)",
    )
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    config.add_backend_argument(p)
    p.add_argument("--agent_config", type=Path, default=config.CONFIG_DIR / "agent.yaml")
    add_settings_argument(
        p,
        "With qmap, e.g. state.window_size_m=[64,64] state.input_size_px=320: a window holding "
        "a large world at the trained metres per pixel",
    )
    config.add_nav_settings_argument(p)
    p.add_argument("--step_limit", type=int, default=60, help="decisions per episode")
    p.add_argument("--path_limit_m", type=float, default=300.0, help="metres per episode")
    p.add_argument(
        "--start_mode", default="random", help="random (seeded) | '' the world's own start | list"
    )
    p.add_argument("--until", type=float, help="rho that ends an episode (default: the world's)")
    p.add_argument("--json", type=Path)
    p.add_argument("--markdown", type=Path)
    p.add_argument("--plots", type=Path, help="folder for box plots and coverage curves")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.compare:
        try:
            text = compare_markdown([json.loads(p.read_text()) for p in args.compare])
        except (OSError, ValueError, KeyError) as e:
            print(f"evaluate: {e}", file=sys.stderr)
            return 2
        if args.markdown:
            args.markdown.write_text(text)
        print(text)
        return 0
    if not args.worlds:
        parser.error("--worlds is required (unless --compare)")
    try:
        cfg = evaluation_config(args.agent_config, dict(args.set), args.until)
        policy = make_policy(args.policy, args.seed, args.checkpoint, cfg, dict(args.set))
        cfg = episode_config(policy, cfg)
        # Names, YAML paths, folders of worlds and gen:A:B sets, as train takes them.
        worlds = [Path(p) for w in args.worlds for p in config.resolve_worlds(w)]
        for w in worlds:
            if not w.exists():
                raise ValueError(f"no world {w}")
    except (ValueError, OSError) as e:
        print(f"evaluate: {e}", file=sys.stderr)
        return 2
    # The simulator, SLAM and navigation options, read once for every episode of the run.
    if args.nav_set and args.backend == "ros":
        print("evaluate: --nav_set is for --backend core or grid", file=sys.stderr)
        return 2
    in_process = args.backend in ("core", "grid")
    options = config.load_env_options(nav_settings=args.nav_set) if in_process else None
    raw: dict[str, list] = {}
    shipped = {"d3qn": config.SHIPPED_POLICY, "utility": config.SHIPPED_UTILITY}
    with tqdm(total=len(worlds) * args.episodes, disable=args.quiet, unit="episode") as bar:
        if args.backend == "ros":
            raw = evaluate_ros(args, worlds, cfg, policy, bar)
        for w in worlds if in_process else []:
            bar.set_description(w.stem)
            raw[w.stem] = evaluate_core(args, str(w), cfg, policy, bar, options)
    results = {
        "policy": args.policy,
        "checkpoint": str(args.checkpoint or shipped[args.policy])
        if args.policy in shipped
        else "",
        "backend": args.backend,
        "seed": args.seed,
        "per_world": {w: summarize(eps) for w, eps in raw.items()},
        "overall": summarize([e for eps in raw.values() for e in eps]),
        "episodes": {
            w: [{k: v for k, v in e.items() if k != "curve"} for e in eps] for w, eps in raw.items()
        },
    }
    text = markdown(results, args.policy, args)
    print(text)
    if args.json:
        args.json.write_text(json.dumps(_finite(results), indent=2) + "\n")
    if args.markdown:
        args.markdown.write_text(text)
    if args.plots:
        plots(results, raw, args.plots, args.policy)
    return 0


def _finite(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_finite(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
