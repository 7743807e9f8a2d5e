"""Score exploration episodes from a bag alone (rosbags, no ROS needed), e.g. a run recorded on a
robot with `record:=true`.

    analyze_bag BAG [--world worlds/simple.yaml] [--json out.json]

Episodes are the SLAM's mapping sessions (`/map` info.map_load_time, one per reset; in a
training bag the first session is the start-up before the first reset). Per episode: L and R
from the `/odom` messages stamped while a goal runs (the stamp of `/explore_decision/goal` to
that of the next `/move_base/result`, as the decision node counts them; the whole session
without goals in the bag), S = k1 L + k2 R (config/agent.yaml), the entropy reduction from the
session's first map to the map the node scored after its last result (the first within
--map_wait_s, else the last before; nat m^2),
eta = reduction / S, and with --world the exploration rate rho against the free area reachable
from the start (`/ground_truth` at the session's start). Where the bag holds the decision node's
`/explore_decision/episode` lines, they are printed beside for comparison.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from explore import config
from explore.decision import load_agent_config
from explore.decision.rewards import exploration_rate, map_information, path_cost
from explore.exploration import map_after, odometry_between, reachable_free_area_m2
from explore.ros_msgs import grid_of, yaw_of


def read_bag(path: Path) -> dict[str, list]:
    """The messages that matter, in time order: (t [s], message) per topic."""
    from rosbags.rosbag1 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    wanted = {
        "/map",
        "/odom",
        "/ground_truth",
        "/explore_decision/episode",
        "/explore_decision/goal",
        "/move_base/result",
    }
    out: dict[str, list] = {t: [] for t in wanted}
    with Reader(path) as reader:
        conns = [c for c in reader.connections if c.topic in wanted]
        for c in conns:  # types the built-in store lacks (move_base_msgs): from the bag itself
            if c.msgtype not in store.types:
                store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        for conn, t_ns, raw in reader.messages(connections=conns):
            out[conn.topic].append((t_ns * 1e-9, store.deserialize_ros1(raw, conn.msgtype)))
    return out


def _stamp(t: Any) -> float:
    """A rosbags builtin_interfaces/Time in seconds."""
    return t.sec + t.nanosec * 1e-9


def episodes_from(
    msgs: dict[str, list], cfg, world=None, map_wait_s: float = 1.5
) -> list[dict[str, Any]]:
    sessions: dict[float, list] = {}
    for _, m in msgs["/map"]:
        sessions.setdefault(_stamp(m.info.map_load_time), []).append(m)
    starts = sorted(sessions)
    goals = [_stamp(g.header.stamp) for _, g in msgs["/explore_decision/goal"]]
    poses = [
        (
            _stamp(o.header.stamp),
            o.pose.pose.position.x,
            o.pose.pose.position.y,
            yaw_of(o.pose.pose.orientation),
        )
        for _, o in msgs["/odom"]
    ]
    results = [_stamp(r.header.stamp) for _, r in msgs["/move_base/result"]]
    out = []
    for k, start in enumerate(starts):
        end = starts[k + 1] if k + 1 < len(starts) else math.inf
        maps = sessions[start]
        # Motion counts from a goal's stamp to its result's stamp, as the decision node counts
        # it; without goals in the bag (another goal sender), all of the session.
        spans = []
        for g in goals:
            done = [r for r in results if r >= g]
            if start <= g < end:
                spans.append((g, done[0] if done else end))
        if not goals:
            spans = [(start, end)]
        length = rotation = 0.0
        for a, b in spans:
            d_l, d_r = odometry_between(poses, a, b)
            length, rotation = length + d_l, rotation + d_r
        # The episode's last map is the one the node scored after its last result; a session
        # without goals (another goal sender) ends with its last map.
        first = maps[0]
        last = maps[-1]
        if goals and spans:
            i = map_after([_stamp(m.header.stamp) for m in maps], spans[-1][1], map_wait_s)
            last = maps[i] if i is not None else first
        res = last.info.resolution
        s = path_cost(cfg, length, rotation)
        form = cfg.reward.cell_entropy
        d_h = map_information(grid_of(last), res, form) - map_information(grid_of(first), res, form)
        rec = {
            "episode": k + 1,
            "session_start_s": start,
            "session_end_s": end,
            "maps": len(maps),
            "path_length_m": length,
            "rotation_rad": rotation,
            "path_cost": s,
            "entropy_reduction": d_h,
            "efficiency": d_h / s if s > 0 else 0.0,
            "rho": None,
        }
        truth = [m for _, m in msgs["/ground_truth"] if _stamp(m.header.stamp) >= start]
        if world is not None and truth:
            w = world.map
            start_xy = (truth[0].pose.pose.position.x, truth[0].pose.pose.position.y)
            area = reachable_free_area_m2(
                w.cells, w.resolution_m, (w.origin_x_m, w.origin_y_m), start_xy
            )
            rec["rho"] = exploration_rate(grid_of(last), res, area, cfg.grid.occupied_threshold)
        out.append(rec)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="analyze_bag",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("bag", type=Path)
    p.add_argument("--world", help="world name or YAML: ground truth for rho")
    p.add_argument("--agent_config", type=Path, default=config.CONFIG_DIR / "agent.yaml")
    p.add_argument(
        "--map_wait_s",
        type=float,
        default=1.5,
        help="the decision node's ~map_wait_s of the run: how long after a result it waits "
        "for the map that scores the goal [s]",
    )
    p.add_argument("--json", type=Path)
    args = p.parse_args(argv)
    try:
        from explore import _core

        world = _core.load_world(str(config.resolve_world(args.world))) if args.world else None
        msgs = read_bag(args.bag)
    except Exception as e:  # an unreadable bag or world: one clear line
        print(f"analyze_bag: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    eps = episodes_from(msgs, load_agent_config(args.agent_config), world, args.map_wait_s)
    live = [json.loads(m.data) for _, m in msgs["/explore_decision/episode"]]
    header = (
        "| session | L [m] | R [rad] | S | entropy red. | eta | rho | live L | live S | live rho |"
    )
    print(header + "\n" + "|---" * 10 + "|")
    for e in eps:
        # The node's line for this session: the episode that ended inside it (clock_s).
        lv = next(
            (x for x in live if e["session_start_s"] <= x["clock_s"] < e["session_end_s"]), None
        )
        rho = "-" if e["rho"] is None else f"{e['rho']:.3f}"
        extra = "- | - | -"
        if lv is not None:
            live_rho = "-" if lv["rho"] is None else f"{lv['rho']:.3f}"
            extra = f"{lv['path_length_m']:.2f} | {lv['path_cost']:.2f} | {live_rho}"
        print(
            f"| {e['episode']} | {e['path_length_m']:.2f} | {e['rotation_rad']:.2f} | "
            f"{e['path_cost']:.2f} | {e['entropy_reduction']:.2f} | {e['efficiency']:.3f} | "
            f"{rho} | {extra} |"
        )
    if args.json:
        args.json.write_text(json.dumps({"episodes": eps, "live": live}, indent=2) + "\n")
    return 0
