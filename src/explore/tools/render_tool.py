"""Pictures from worlds and run folders.

    render world WORLD --out world.png          a world's ground truth and start poses
    render curves RUN_DIR --out curves.png      return, rho and loss against decisions
                                                (thesis figures 4.13-4.14), and a table of
                                                their means per --window episodes
    render search MODEL.json --out search.png   a policy_search model's learning curve:
                                                objective and mean weights per generation
    render episode WORLD --policy frontier --gif ep.gif [--png final.png]
           [--checkpoint CKPT --policy d3qn --qmap q.png] [--seed S] [--step_limit N]
                                                one episode on the core backend: an animated
                                                GIF (a frame per decision: map, frontiers
                                                magenta, trajectory, goals, action points
                                                coloured as in thesis figure 3.7; with d3qn
                                                the Q-values over the action grid), the final
                                                frame as PNG, and the first decision's Q-value
                                                heatmap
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
    s = sub.add_parser("search")
    s.add_argument("model", type=Path, help="a policy_search model file")
    s.add_argument("--out", type=Path, required=True)
    e = sub.add_parser("episode")
    e.add_argument("world")
    e.add_argument(
        "--policy", default="frontier", choices=("frontier", "nearest", "random", "d3qn")
    )
    e.add_argument("--checkpoint", type=Path, help="d3qn: the agent's checkpoint")
    e.add_argument("--agent_config", type=Path, default=config.CONFIG_DIR / "agent.yaml")
    e.add_argument("--seed", type=int, default=0, help="start pose and policy seed")
    e.add_argument("--start_mode", default="random", help="random, or '' for the world's start")
    e.add_argument("--step_limit", type=int, default=60, help="decisions at most")
    e.add_argument("--path_limit_m", type=float, default=300.0)
    e.add_argument("--gif", type=Path, help="animated episode")
    e.add_argument("--png", type=Path, help="the final frame")
    e.add_argument("--qmap", type=Path, help="d3qn: Q-values of the first decision")
    e.add_argument("--frame_ms", type=int, default=700)
    args = p.parse_args(argv)
    try:
        if args.what == "world":
            render.render_world(config.resolve_world(args.world), args.out)
        elif args.what == "episode":
            return _episode(args)
        elif args.what == "search":
            rows = render.search_curves(args.model, args.out)
            print("| generation | best [m] | mean [m] | median [m] |\n|---|---|---|---|")
            for i, r in enumerate(rows):
                print(
                    f"| {i} | {r['best_objective_m']:.0f} | {r['mean_objective_m']:.0f} |"
                    f" {r['population_median_m']:.0f} |"
                )
        else:
            bins = render.training_curves(args.run_dir, args.out, args.window)
            print("| episodes | mean return | mean rho | mean loss |\n|---|---|---|---|")
            for i, n in enumerate(bins["episodes"]):
                cells = [bins[k][i] for k in ("return", "rho", "loss")]
                print(
                    f"| {n} | " + " | ".join("-" if v is None else f"{v:.3f}" for v in cells) + " |"
                )
    except (OSError, ValueError, RuntimeError) as e:
        print(f"render: {e}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}")
    return 0


def _episode(args) -> int:
    from explore.decision import load_agent_config
    from explore.env import CoreBackend
    from explore.exploration import Episode
    from explore.tools.evaluate import episode_config, make_policy, run_episode

    outputs = [args.gif, args.png, args.qmap]
    if not any(outputs):
        raise ValueError("nothing to write: give --gif, --png and/or --qmap")
    if args.qmap and args.policy != "d3qn":
        raise ValueError("--qmap needs --policy d3qn (the Q-values are the agent's)")
    cfg = load_agent_config(args.agent_config)
    policy = make_policy(args.policy, args.seed, args.checkpoint, cfg)
    cfg = episode_config(policy, cfg)
    world = str(config.resolve_world(args.world))
    episode = Episode(cfg, CoreBackend(world, start_mode=args.start_mode, seed=args.seed))
    frames: list[render.Frame] = []

    def on_goal(ep: Episode, goal) -> None:
        q = policy.agent.q_values(ep.state()) if args.policy == "d3qn" else None
        frames.append(render.episode_frame(ep, f"decision {ep.t + 1}", q))

    result = run_episode(episode, policy, args.step_limit, args.path_limit_m, on_goal)
    title = (
        f"{Path(world).stem} {args.policy}: rho {result['rho']:.3f}, "
        f"{result['path_length_m']:.1f} m, {result['decisions']} decisions"
    )
    frames.append(render.episode_frame(episode, title))
    if args.gif:
        render.save_gif(frames, args.gif, args.frame_ms)
    if args.png:
        args.png.parent.mkdir(parents=True, exist_ok=True)
        render.frame_image(frames[-1]).save(args.png)
    if args.qmap:
        args.qmap.parent.mkdir(parents=True, exist_ok=True)
        render.frame_image(frames[0]).save(args.qmap)
    print(title)
    for path in outputs:
        if path:
            print(f"wrote {path}")
    return 0
