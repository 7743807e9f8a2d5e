#!/usr/bin/env python3
"""rostest of `roslaunch explore explore.launch` against the simulator as a plain robot driver
(deploy.test): the safety layer's e-stop and odometry watchdog, killing and respawning the
navigation, the SLAM and the decision node mid-run, exploration of `complex` to completion with
the frontier policy and the map saved in map_server format; then a run with a checkpoint (the
shipped models/qmap_complex.pt, or EXPLORE_DEPLOY_CHECKPOINT) that drives back to its start."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import tempfile
import threading
import time
import unittest
from pathlib import Path

import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger

from explore import _core, config
from explore.decision import exploration_rate
from explore.exploration import reachable_free_area_m2
from explore.map_io import load_map

WORLD = config.resolve_world("complex")
SHIPPED = str(config.PACKAGE_DIR / "models" / "qmap_complex.pt")
DONE = ("policy_done", "no_frontier", "stalled", "step_limit")


class Graph:
    """What the test watches: ground truth, commands to the base, goals, episodes, maps."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.relay = True
        self.truth: Odometry | None = None
        self.cmds: list[tuple[float, Twist]] = []
        self.goals: list[float] = []
        self.episodes: list[dict] = []
        self.sessions: set[float] = set()
        self.odom_pub = rospy.Publisher("/odom", Odometry, queue_size=50)
        rospy.Subscriber("/odom_raw", Odometry, self._on_odom, queue_size=50)
        rospy.Subscriber("/test_hidden/ground_truth", Odometry, self._on_truth, queue_size=50)
        rospy.Subscriber("/cmd_vel", Twist, self._on_cmd, queue_size=100)
        rospy.Subscriber("/explore_decision/goal", rospy.AnyMsg, self._on_goal, queue_size=10)
        rospy.Subscriber("/explore_decision/episode", String, self._on_episode, queue_size=10)
        rospy.Subscriber("/map", OccupancyGrid, self._on_map, queue_size=1)
        self.estop_pub = rospy.Publisher("/explore_safety/estop", Bool, queue_size=1, latch=True)

    def _on_odom(self, msg) -> None:
        if self.relay:
            self.odom_pub.publish(msg)

    def _on_truth(self, msg) -> None:
        with self.lock:
            self.truth = msg

    def _on_cmd(self, msg) -> None:
        with self.lock:
            self.cmds.append((rospy.Time.now().to_sec(), msg))

    def _on_goal(self, _) -> None:
        with self.lock:
            self.goals.append(rospy.Time.now().to_sec())

    def _on_episode(self, msg) -> None:
        with self.lock:
            self.episodes.append(json.loads(msg.data))

    def _on_map(self, msg) -> None:
        with self.lock:
            self.sessions.add(msg.info.map_load_time.to_sec())

    def speed(self) -> float:
        with self.lock:
            t = self.truth.twist.twist.linear if self.truth else None
        return math.hypot(t.x, t.y) if t else 0.0

    def xy(self) -> tuple[float, float]:
        with self.lock:
            p = self.truth.pose.pose.position
        return (p.x, p.y)


def wait_for(what: str, cond, timeout_s: float, period_s: float = 0.02) -> None:
    """Wall-clock wait for cond(); fails the test naming what did not happen."""
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline or rospy.is_shutdown():
            raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")
        time.sleep(period_s)


def start_explore(run_dir: Path, **args) -> subprocess.Popen:
    cmd = [
        "roslaunch",
        "explore",
        "explore.launch",
        "use_sim_time:=true",
        "publish_robot_model:=false",
        f"run_dir:={run_dir}",
    ]
    cmd += [f"{k}:={v}" for k, v in args.items()]
    log = open(run_dir.parent / f"{run_dir.name}.log", "w")  # noqa: SIM115 - kept with the process
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)


def stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()


def kill_node(name: str) -> None:
    subprocess.run(["rosnode", "kill", name], check=True, capture_output=True, timeout=20)


def summary(record: dict) -> str:
    return (
        f"{record['outcome']} after {record['steps']} decisions, "
        f"{record['path_length_m']:.1f} m, {record['wall_time_s']:.0f} s wall"
    )


def coverage(map_yaml: Path, start_xy) -> float:
    """rho of a saved map against the world's free area reachable from start_xy."""
    view = load_map(map_yaml)
    w = _core.load_world(str(WORLD)).map
    area = reachable_free_area_m2(w.cells, w.resolution_m, (w.origin_x_m, w.origin_y_m), start_xy)
    return exploration_rate(view.grid, view.resolution_m, area, 65)


class DeployTest(unittest.TestCase):
    def test_deployed_exploration(self) -> None:
        rospy.init_node("deploy_test")
        g = Graph()
        tmp = Path(tempfile.mkdtemp(prefix="explore_deploy_"))
        run_dir = tmp / "frontier"
        wait_for("ground truth", lambda: g.truth is not None, 60)
        start_xy = g.xy()
        proc = start_explore(run_dir, policy="frontier")
        try:
            self._safety(g)
            self._kills(g, run_dir)
            wait_for(
                "the end of the exploration",
                lambda: any(e["outcome"] in DONE for e in g.episodes),
                420,
            )
            last = g.episodes[-1]
            print(f"frontier: {summary(last)}")
            rho = coverage(run_dir / "map.yaml", start_xy)
            print(f"saved map covers rho {rho:.3f}")
            # Done by the map alone (no frontier of 0.75 m left): the frontier baseline's own
            # rho on complex is 0.902 on average (results/frontier_thesis_worlds.md); the
            # restarted SLAM maps the building a second time. 0.8 catches a run cut short.
            self.assertGreater(rho, 0.8)
            self.assertTrue((run_dir / "map.pgm").exists() and (run_dir / "map.png").exists())
        finally:
            stop(proc)
        self._checkpoint(g, tmp)

    def _moving(self, g: Graph, what: str, timeout_s: float = 90, speed: float = 0.15) -> None:
        wait_for(f"the robot moving ({what})", lambda: g.speed() > speed, timeout_s)

    def _safety(self, g: Graph) -> None:
        self._moving(g, "fast, for the e-stop", speed=0.3)
        # E-stop: at rest within the configured distance, latched until the service clears it.
        limit = rospy.get_param("/explore_safety/estop_stop_distance_m")
        p0, v0 = g.xy(), g.speed()
        g.estop_pub.publish(Bool(True))
        at_rest = []

        def rested() -> bool:
            at_rest.append(g.speed() < 0.005)
            return len(at_rest) > 10 and all(at_rest[-10:])

        wait_for("rest after the e-stop", rested, 10)
        travel = math.dist(p0, g.xy())
        print(f"e-stop at {v0:.2f} m/s: at rest after {travel:.3f} m (limit {limit} m)")
        self.assertLessEqual(travel, limit)
        g.estop_pub.publish(Bool(False))  # not a release
        time.sleep(1.0)
        self.assertLess(g.speed(), 0.005)
        res = rospy.ServiceProxy("/explore_safety/clear_estop", Trigger)()
        self.assertTrue(res.success)
        self._moving(g, "after the e-stop was cleared")
        # Stale odometry: /cmd_vel at zero within the watchdog period.
        timeout = rospy.get_param("/explore_safety/odom_timeout_s")
        period = 1.0 / rospy.get_param("/explore_safety/rate_hz")
        g.relay = False
        t_stop = rospy.Time.now().to_sec()
        time.sleep(2.0)
        with g.lock:
            after = [(t, c) for t, c in g.cmds if t >= t_stop]
        zero = [t for t, c in after if c.linear.x == c.linear.y == c.angular.z == 0.0]
        self.assertTrue(zero, "no zero command after odometry stopped")
        print(
            f"odometry stopped: zero command after {zero[0] - t_stop:.3f} s (watchdog {timeout} s)"
        )
        self.assertLessEqual(zero[0] - t_stop, timeout + 2 * period)
        later = [c for t, c in after if t > zero[0]]
        self.assertTrue(all(c.linear.x == c.linear.y == 0.0 for c in later))
        g.relay = True
        self._moving(g, "odometry back")

    def _kills(self, g: Graph, run_dir: Path) -> None:
        # Navigation dies: the safety layer stops the robot; it respawns and the run goes on.
        goals = len(g.goals)
        kill_node("/explore_nav")
        wait_for("rest without navigation", lambda: g.speed() < 0.01, 15)
        self._moving(g, "navigation respawned", 120)
        wait_for("a goal after navigation came back", lambda: len(g.goals) > goals, 120)
        # SLAM dies: a new mapping session, and the run goes on.
        sessions, goals = len(g.sessions), len(g.goals)
        kill_node("/explore_slam")
        wait_for("a map of the respawned SLAM", lambda: len(g.sessions) > sessions, 60)
        wait_for("a goal on the new map", lambda: len(g.goals) > goals, 120)
        # The decision node dies: the map so far is on disk; its successor goes on.
        self.assertIsNotNone(load_map(run_dir / "map.yaml"))
        goals = len(g.goals)
        kill_node("/explore_decision")
        self.assertGreater(load_map(run_dir / "map.yaml").grid.size, 0)
        wait_for("a goal of the respawned decision node", lambda: len(g.goals) > goals, 120)

    def _checkpoint(self, g: Graph, tmp: Path) -> None:
        from explore.decision import D3QNAgent, load_agent_config, save_policy, state_shape
        from explore.exploration import n_actions

        # The shipped policy (models/), or EXPLORE_DEPLOY_CHECKPOINT, else a fresh network.
        given = os.environ.get("EXPLORE_DEPLOY_CHECKPOINT") or SHIPPED
        if Path(given).exists():
            ckpt = Path(given)
        else:
            cfg = load_agent_config()
            ckpt = save_policy(tmp / "policy.pt", D3QNAgent(cfg, n_actions(cfg), state_shape(cfg)))
        run_dir = tmp / "d3qn"
        n = len(g.episodes)
        proc = start_explore(run_dir, policy="d3qn", checkpoint=ckpt, return_to_start="true")
        try:
            wait_for(
                "the end of the d3qn run",
                lambda: any(e["outcome"] in DONE for e in g.episodes[n:]),
                300,
            )
            last = g.episodes[-1]
            print(f"d3qn: {summary(last)}, back at the start: {last.get('returned_to_start')}")
            self.assertTrue((run_dir / "map.yaml").exists())
            self.assertIn("returned_to_start", last)
            print(f"d3qn map covers rho {coverage(run_dir / 'map.yaml', g.xy()):.3f}")
        finally:
            stop(proc)


if __name__ == "__main__":
    rostest.rosrun("explore", "deploy", DeployTest)
