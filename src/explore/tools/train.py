"""Train (or evaluate) the D3QN-PER agent on any backend, writing the same run folder.

    train --backend core --world simple --steps 10000 --run_dir runs/simple [--envs 2]
    train --backend ros  --world simple --steps 10000 --run_dir runs/simple   # = train.launch
    train --backend core --mode eval --checkpoint runs/simple/checkpoint.pt --episodes 20 ...
    train --backend core --world gen:0:10000 --network qmap --run_dir runs/generalist
    train --backend grid --world gen:0:10000 ...   # explore.gridsim's grid model, no physics

--world also takes a folder of worlds or generated buildings (gen:A:B, seeds 0-9999 are the
training set; explore.world_gen), one drawn per episode with random starts. --wall_time_s stops
with a checkpoint after that long (the recipes of `make train-*`; --resume continues).

--backend core steps the C++ simulator, SLAM and navigator in this process (explore.env), with
--envs environments on threads beside the learner; --backend ros runs `roslaunch explore
train.launch` with the same arguments. Both write run_dir/episodes.jsonl, checkpoint.pt, tb/
(explore.training), and a checkpoint of one backend loads on the other. Interrupt with Ctrl-C:
the checkpoint is saved, and --resume continues it. A resume must match the run's agent
configuration (the checkpoint) and, on the core and grid backends, the backend, --world,
--start_mode and the resolved options (run_dir/config.json; the core: simulator, SLAM and
navigation, the grid model: its own):
other --set or --nav_set values, or an edited config file, are refused, naming the differences.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

from explore import config
from explore.decision.config import add_settings_argument


def _bool(text: str) -> bool:
    if text.lower() not in ("true", "false", "1", "0"):
        raise argparse.ArgumentTypeError(f"expected true or false, not '{text}'")
    return text.lower() in ("true", "1")


def _path(text: str) -> Path | None:
    return Path(text) if text else None  # launch files pass '' for "none"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    config.add_backend_argument(p)
    p.add_argument("--mode", choices=("train", "eval"), default="train")
    p.add_argument(
        "--world",
        default="simple",
        help="world name or YAML; core: also a folder of worlds or gen:A:B (generated seeds "
        "A..B-1), one drawn per episode",
    )
    p.add_argument("--run_dir", type=Path, required=True)
    p.add_argument("--steps", type=int, default=10000, help="train: decisions in total")
    p.add_argument("--episodes", type=int, default=0, help="episodes in total; 0 = no limit")
    p.add_argument(
        "--resume", nargs="?", const=True, default=False, type=_bool, help="continue run_dir"
    )
    p.add_argument("--checkpoint", type=_path, help="eval: the trained checkpoint")
    p.add_argument(
        "--init_from",
        type=_path,
        help="core, new run: start from this checkpoint's network weights (a warm start; "
        "its network unless --network is given)",
    )
    p.add_argument("--agent_config", type=Path, default=config.CONFIG_DIR / "agent.yaml")
    add_settings_argument(p, "E.g. actions.mask_invalid=true")
    config.add_nav_settings_argument(p)
    p.add_argument("--reward", default="", help="entropy | known_points (default: agent.yaml)")
    p.add_argument("--network", default="", help="thesis_cnn | resnet | qmap (default: agent.yaml)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--start_mode", default="", help="'' world default | list | random")
    p.add_argument("--envs", type=int, default=1, help="core: environments in parallel")
    p.add_argument("--checkpoint_every", type=int, default=50, help="episodes")
    p.add_argument("--render_every", type=int, default=50, help="episodes; 0 = never")
    p.add_argument(
        "--wall_time_s", type=float, default=0.0, help="stop with a checkpoint after this; 0 = none"
    )
    return p


def run_core(args: argparse.Namespace) -> int:
    from explore.decision import checkpoint_overrides, load_agent_config
    from explore.env import CoreBackend, WorldSetBackend
    from explore.training import Run, RunOptions

    overrides: dict = {}
    if args.mode == "eval" and args.checkpoint is not None:
        overrides = checkpoint_overrides(args.checkpoint)  # its network, acting as it learnt to
    elif args.init_from is not None:
        overrides["network"] = checkpoint_overrides(args.init_from)["network"]
    overrides |= dict(args.set)
    if args.network:
        overrides["network"] = args.network
    if args.reward:
        overrides["reward.kind"] = args.reward
    cfg = load_agent_config(args.agent_config, **overrides)
    worlds = config.resolve_worlds(args.world)
    env_options = config.load_env_options(nav_settings=args.nav_set)
    recorded_options = config.option_fields(env_options)  # for a resume to compare
    if args.backend == "grid":
        from explore.gridsim import GridBackend, GridSimOptions

        grid = GridSimOptions.from_env_options(env_options)
        recorded_options = asdict(grid)  # the grid model reads only these of the stack's
        start_mode = args.start_mode or ("random" if len(worlds) > 1 else "")
        backends = [
            GridBackend(worlds, grid, start_mode=start_mode, seed=args.seed + 1000 * i)
            for i in range(max(1, args.envs))
        ]
    elif len(worlds) == 1:
        backends = [
            CoreBackend(
                worlds[0], start_mode=args.start_mode, seed=args.seed + i, options=env_options
            )
            for i in range(max(1, args.envs))
        ]
    else:  # a world set: each environment draws its own world per episode
        backends = [
            WorldSetBackend(
                worlds,
                start_mode=args.start_mode or "random",
                seed=args.seed + 1000 * i,
                options=env_options,
            )
            for i in range(max(1, args.envs))
        ]
    options = RunOptions(
        run_dir=args.run_dir,
        mode=args.mode,
        steps=args.steps,
        episodes=args.episodes,
        resume=args.resume,
        checkpoint=args.checkpoint,
        init_from=args.init_from,
        checkpoint_every=args.checkpoint_every,
        render_every=args.render_every,
        seed=args.seed,
        wall_time_s=args.wall_time_s,
        environment={
            "backend": args.backend,
            "world": str(args.world),
            "start_mode": args.start_mode,
            "options": recorded_options,
        },
    )
    run = Run(options, cfg, backends)
    # Ctrl-C: finish through Run's shutdown path (checkpoint) rather than a traceback.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        run.run()
    except KeyboardInterrupt:
        print("train: interrupted; checkpoint saved" if args.mode == "train" else "interrupted")
        return 130
    return 0


def run_ros(args: argparse.Namespace) -> int:
    if args.init_from is not None or args.set or args.nav_set:
        print(
            "train: --init_from, --set and --nav_set are for --backend core or grid",
            file=sys.stderr,
        )
        return 2
    launch_args = {
        "world_yaml": config.resolve_world(args.world).resolve(),
        "mode": args.mode,
        "run_dir": args.run_dir.resolve(),
        "steps": args.steps,
        "episodes": args.episodes,
        "resume": str(args.resume).lower(),
        "checkpoint": args.checkpoint.resolve() if args.checkpoint else "",
        "agent_config": args.agent_config.resolve(),
        "reward": args.reward,
        "network": args.network,
        "seed": args.seed,
        "start_mode": args.start_mode,
        "checkpoint_every": args.checkpoint_every,
        "render_every": args.render_every,
    }
    cmd = ["roslaunch", "explore", "train.launch"] + [f"{k}:={v}" for k, v in launch_args.items()]
    return subprocess.call(cmd)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    # roslaunch appends __name:= and __log:= to a node's arguments.
    args = build_parser().parse_args([a for a in argv if not a.startswith("__")])
    try:
        return run_ros(args) if args.backend == "ros" else run_core(args)
    except (ValueError, FileExistsError, RuntimeError) as e:
        print(f"train: {e}", file=sys.stderr)
        return 2
