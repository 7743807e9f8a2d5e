"""Drives the simulated robot through the ROS graph (explore_sim + explore_nav, lockstep) to
random reachable goals and scores the navigation.

    nav_eval --world worlds/complex.yaml --goals 50 --seed 1 [--map gt|slam] --json out.json

Goals are free poses at least --clearance_m from walls that the A* of the navigation core
reaches from the robot's current pose on the ground-truth map; the robot drives from one goal to
the next without resets. Per goal: success (SUCCEEDED and within --tolerance_m of the goal by
ground truth), collisions (rising edges of /bumper), sim time, and path ratio = driven length
(the simulator's true odometer) / length of the smoothed A* path; belief error (the pose of the
last feedback against the true pose at its stamp: localisation, SLAM drift or a stale transform).
Writes {"success_rate", "collisions", "mean_time_s", "mean_path_ratio", ...}.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from explore import _core, config
from explore.rosgraph import launched, wait_for_server

# A true pose read within this of the last feedback's stamp is the truth at that feedback [s]
# (ground truth comes with every odometry tick, at 40 Hz; this process reads only the latest).
BELIEF_MATCH_S = 0.05


def sample_goals(world: _core.World, n: int, clearance_m: float, seed: int) -> list[_core.Pose2]:
    """n random free poses with clearance, uniformly over the free cells."""
    costmap = _core.Costmap(_core.CostmapOptions())
    costmap.set_map(world.map)
    rng = np.random.default_rng(seed)
    m = world.map
    free = np.argwhere(m.cells == 0)
    goals: list[_core.Pose2] = []
    while len(goals) < n:
        cy, cx = free[rng.integers(len(free))]
        if costmap.distance_m(int(cx), int(cy)) < clearance_m:
            continue
        x = m.origin_x_m + (cx + 0.5) * m.resolution_m
        y = m.origin_y_m + (cy + 0.5) * m.resolution_m
        goals.append(_core.Pose2(float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
    return goals


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--world", default="complex", help="world name or YAML path")
    parser.add_argument("--goals", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--map", choices=["gt", "slam"], default="gt", help="map source")
    parser.add_argument("--clearance_m", type=float, default=0.3)
    parser.add_argument("--tolerance_m", type=float, default=0.25)
    parser.add_argument("--goal_timeout_s", type=float, default=120.0, help="sim seconds per goal")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--log", type=Path, help="roslaunch output (default: none)")
    args = parser.parse_args(argv)
    world_yaml = config.resolve_world(args.world)
    try:
        world = _core.load_world(str(world_yaml))
    except ValueError as e:
        print(f"nav_eval: {e}", file=sys.stderr)
        return 2

    import actionlib
    import rospy
    from actionlib_msgs.msg import GoalStatus
    from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

    DONE_STATES = {  # noqa: N806 - a constant of this function's imports
        GoalStatus.SUCCEEDED,
        GoalStatus.ABORTED,
        GoalStatus.PREEMPTED,
        GoalStatus.REJECTED,
        GoalStatus.RECALLED,
        GoalStatus.LOST,
    }
    from nav_msgs.msg import Odometry

    from explore.msg import Bumper, Odometer

    launch = config.PACKAGE_DIR / "launch" / "sim_nav.launch"
    results = []
    t_wall = time.monotonic()
    with launched(
        launch, {"world_yaml": world_yaml, "seed": args.seed, "map": args.map}, log=args.log
    ) as graph:
        rospy.init_node("nav_eval", anonymous=True, disable_signals=True)
        state = {"pose": None, "odometer": 0.0, "bumps": 0, "touching": False}
        # Recent true positions by stamp [s]: the navigation's belief is compared with the
        # truth at the same instant (the last feedback this process has read can be several
        # control cycles older than the goal's end when the machine is busy).
        truth_by_stamp: collections.deque = collections.deque(maxlen=2000)

        def on_truth(msg: Odometry) -> None:
            q = msg.pose.pose.orientation
            yaw = 2.0 * math.atan2(q.z, q.w)
            state["pose"] = (msg.pose.pose.position.x, msg.pose.pose.position.y)
            state["stamp"] = msg.header.stamp
            state["pose3"] = _core.Pose2(state["pose"][0], state["pose"][1], yaw)
            truth_by_stamp.append((msg.header.stamp.to_sec(), *state["pose"]))

        def on_odometer(msg: Odometer) -> None:
            state["odometer"] = msg.distance_m

        def on_bumper(msg: Bumper) -> None:
            touching = msg.front or msg.rear
            if touching and not state["touching"]:
                state["bumps"] += 1
            state["touching"] = touching

        feedback: dict = {}

        def on_feedback(f: object) -> None:
            feedback["p"] = f.base_position.pose
            feedback["t"] = f.base_position.header.stamp.to_sec()

        # queue_size 1: in lockstep the simulator outruns Python, and a longer queue makes every
        # pose read late (a busy machine lagged by seconds). So the truth at a feedback's stamp
        # is found only when this process read one then (belief_error_m None otherwise).
        rospy.Subscriber("/ground_truth", Odometry, on_truth, queue_size=1)
        rospy.Subscriber("/explore_sim/odometer", Odometer, on_odometer, queue_size=1)
        rospy.Subscriber("/bumper", Bumper, on_bumper, queue_size=100)
        client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        deadline = time.monotonic() + 60.0
        while not wait_for_server(client, 1.0) or state["pose"] is None:
            if time.monotonic() > deadline:
                print("nav_eval: move_base or /ground_truth did not come up", file=sys.stderr)
                return 1
            time.sleep(0.05)  # the server is up: do not spin while the first pose is on its way
        # The map frame: the world itself with the ground-truth map; with SLAM, the robot's pose
        # when the SLAM started (its first keyframe), read off while the robot still stands.
        world_to_map = _core.Pose2()
        if args.map == "slam":
            world_to_map = state["pose3"]
        costmap = _core.Costmap(_core.CostmapOptions())
        costmap.set_map(world.map)
        astar = _core.AStarPlanner()
        goals = sample_goals(world, args.goals * 3, args.clearance_m, args.seed)
        for goal in goals:
            if len(results) == args.goals:
                break
            start = state["pose"]
            plan = astar.plan(costmap, np.array(start), np.array([goal.x, goal.y]))
            if not plan.ok():
                continue  # unreachable from here: not a navigation test
            path = np.array(_core.smooth_path(costmap, plan.cells))
            shortest = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
            if shortest < 0.5:
                continue
            g = MoveBaseGoal()
            in_map = _core.between(world_to_map, goal)
            g.target_pose.header.frame_id = "map"
            g.target_pose.pose.position.x = in_map.x
            g.target_pose.pose.position.y = in_map.y
            g.target_pose.pose.orientation.z = math.sin(in_map.yaw / 2)
            g.target_pose.pose.orientation.w = math.cos(in_map.yaw / 2)
            odometer0, bumps0 = state["odometer"], state["bumps"]
            t0 = rospy.Time.now()
            feedback.clear()
            client.send_goal(g, feedback_cb=on_feedback)
            # Poll in wall time: a dead graph stops the clock, and a sim-time wait never ends.
            finished = False
            while rospy.Time.now() - t0 < rospy.Duration(args.goal_timeout_s):
                if client.get_state() in DONE_STATES:
                    finished = True
                    break
                if not graph.alive():
                    print("nav_eval: the ROS graph died (see --log)", file=sys.stderr)
                    return 1
                time.sleep(0.01)
            if not finished:
                client.cancel_goal()
            elapsed = (rospy.Time.now() - t0).to_sec()
            # The pose after the goal ended: in lockstep the simulator outruns this process, so
            # wait (in wall time) for a ground-truth message stamped after the end.
            done_at = rospy.Time.now()
            wall_deadline = time.monotonic() + 10.0
            while state["stamp"] < done_at and time.monotonic() < wall_deadline:
                time.sleep(0.005)
            end = state["pose"]
            error = math.hypot(end[0] - goal.x, end[1] - goal.y)
            # Where the navigation last said it was (its map frame) against the truth then.
            believed = feedback.get("p")
            belief_error = None
            if believed:
                b = _core.compose(
                    world_to_map, _core.Pose2(believed.position.x, believed.position.y)
                )
                # copy(): one C call, so the subscriber thread cannot append during the search.
                recent = truth_by_stamp.copy()
                t_truth, *xy = min(recent, key=lambda r: abs(r[0] - feedback["t"]))
                if abs(t_truth - feedback["t"]) <= BELIEF_MATCH_S:
                    belief_error = math.hypot(b.x - xy[0], b.y - xy[1])
            status = client.get_state() if finished else GoalStatus.ABORTED
            ok = status == GoalStatus.SUCCEEDED and error <= args.tolerance_m
            results.append(
                {
                    "success": ok,
                    "status": client.get_goal_status_text() if finished else "timeout",
                    "time_s": elapsed,
                    "path_ratio": (state["odometer"] - odometer0) / shortest,
                    "collisions": state["bumps"] - bumps0,
                    "error_m": error,
                    "belief_error_m": belief_error,
                }
            )
            r = results[-1]
            print(
                f"goal {len(results)}/{args.goals}: {'ok  ' if ok else 'FAIL'} {r['status']:<14}"
                f" {elapsed:6.1f} s  path ratio {r['path_ratio']:.2f}  error {error:.2f} m"
                f"  (belief off by {belief_error or 0:.2f} m)",
                flush=True,
            )
        rospy.signal_shutdown("done")
    ok = [r for r in results if r["success"]]
    summary = {
        "world": str(world_yaml),
        "map": args.map,
        "goals": len(results),
        "success_rate": len(ok) / max(1, len(results)),
        "collisions": int(sum(r["collisions"] for r in results)),
        "mean_time_s": float(np.mean([r["time_s"] for r in ok])) if ok else None,
        "mean_path_ratio": float(np.mean([r["path_ratio"] for r in ok])) if ok else None,
        "failures": sorted({r["status"] for r in results if not r["success"]}),
        "wall_s": time.monotonic() - t_wall,
    }
    print(
        f"nav_eval {world_yaml.stem} ({args.map} map): success {summary['success_rate']:.2f},"
        f" {summary['collisions']} collisions, mean time {summary['mean_time_s']} s,"
        f" path ratio {summary['mean_path_ratio']}, wall {summary['wall_s']:.0f} s"
    )
    if args.json:
        args.json.write_text(json.dumps({**summary, "per_goal": results}, indent=2) + "\n")
    return 0
