"""explore_decision: the decision module as a rospy node (thesis 3.3, figure 4.10).

Reads `/map` (the SLAM's OccupancyGrid), the pose from tf map -> base_link, `/odom` (distance
and angle driven) and `/bumper`; sends each goal through the `move_base` action and waits for
its result with a timeout in ROS time (sim time in simulation); between episodes it resets the
simulator (`/explore_sim/reset`) and the SLAM (`/explore_slam/reset`) through their services,
never by restarting nodes. The loop itself (state, reward, learning, run folder, checkpoints)
is `explore.training.Run`, shared with the in-process backend.

Publishes `~goal` (PoseStamped), `~state` (Image, the network input as RGB, north up),
`~q_values` (Image 32FC1 over the action grid) and `~episode` (String, the episode's JSON line).
Private parameters: see PARAMS below and launch/train.launch; an unknown one is an error.
"""

from __future__ import annotations

import collections
import json
import math
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from explore import _core, config
from explore.decision import checkpoint_overrides, load_agent_config
from explore.decision.config import AGENT_YAML
from explore.deploy import CompletionOptions
from explore.exploration import (
    MapView,
    NavResult,
    Observation,
    map_after,
    odometry_between,
    reachable_free_area_m2,
)
from explore.ros_msgs import grid_of, yaw_of
from explore.rosgraph import wait_for_server
from explore.training import Interrupted, Run, RunOptions

# /odom messages kept for the goal in progress: 500 s at the simulator's 40 Hz, more than the
# 120 s goal timeout at any usual driver rate.
ODOM_LOG_LEN = 20_000

# name: (default, meaning). Times are ROS time (sim time when use_sim_time).
PARAMS: dict[str, tuple[Any, str]] = {
    "mode": ("train", "train | eval | deploy"),
    "policy": ("d3qn", "d3qn (the agent) | frontier | nearest | random (baselines: eval/deploy)"),
    "world": ("", "world YAML the simulator runs (ground truth for rho); empty on a robot"),
    "agent_config": (str(AGENT_YAML), "agent.yaml to read"),
    "reward": ("", "overrides reward.kind (entropy | known_points); empty keeps agent.yaml's"),
    "network": ("", "overrides network (thesis_cnn | resnet | qmap); empty keeps agent.yaml's"),
    "seed": (0, "agent seed (network, exploration, replay); the simulator's at the first reset"),
    "steps": (10000, "train: total decisions, then the node exits"),
    "episodes": (0, "total episodes, then the node exits; 0 = no limit (eval/deploy: 1)"),
    "run_dir": ("", "run folder (logs, checkpoints, TensorBoard); required"),
    "resume": (False, "train: continue from run_dir/checkpoint.pt"),
    "checkpoint": ("", "eval/deploy: the trained checkpoint to load"),
    "checkpoint_every": (50, "episodes between checkpoints (one is also written at shutdown)"),
    "render_every": (50, "episodes between PNGs of the final map; 0 = never"),
    "start_mode": ("", "simulator reset mode: '' world default | list | random"),
    "goal_timeout_s": (120.0, "a goal not reached in this much ROS time is cancelled [s]"),
    "map_wait_s": (1.5, "after a goal, wait this long for the map to catch up [s]"),
    "hold_topic": (
        "",
        "explore_nav's ~holding (train.launch: it holds sim time between goals): the observed"
        " pose is then the one at the held scan, where the graph stands, as the in-process"
        " backend's after it stood; empty: the latest pose once the map has come",
    ),
    "startup_timeout_s": (60.0, "wall time to wait for move_base, /map and tf [s]"),
    "reset_services": (True, "reset simulator and SLAM between episodes (false on a robot)"),
    "step_limit": (0, "decisions per episode; 0 = the world's, else agent.yaml's"),
    "return_to_start": (False, "deploy: drive back to the start pose when done"),
    "stay_when_done": (False, "deploy: stay up after the last episode (respawn would restart it)"),
    "server_timeout_s": (5.0, "deploy: move_base silent this long (wall) is lost; goal failed [s]"),
    "min_frontier_m": (0.75, "deploy: shorter frontiers do not keep exploration going [m]"),
    "stall_decisions": (5, "deploy: done when the known area grew less than stall_gain_m2 ..."),
    "stall_gain_m2": (0.5, "deploy: ... over this many decisions [m^2]"),
    "map_frame": ("map", "frame of /map and of the goals"),
    "base_frame": ("base_link", "the robot's frame"),
}


def read_params(defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    """The node's private parameters; defaults overrides PARAMS' defaults (explore_frontier)."""
    import rospy

    given = (defaults or {}) | rospy.get_param("~", {})
    unknown = sorted(set(given) - set(PARAMS))
    if unknown:
        raise ValueError(
            "unknown parameters: "
            + ", ".join(f"~{k}" for k in unknown)
            + f" (known: {', '.join(sorted(PARAMS))})"
        )
    out = {}
    for key, (default, _) in PARAMS.items():
        value = given.get(key, default)
        if isinstance(default, bool) and not isinstance(value, bool):
            raise ValueError(f"~{key}: expected true or false, got {value!r}")
        out[key] = type(default)(value)
    return out


def _done_states() -> set[int]:
    from actionlib_msgs.msg import GoalStatus

    return {
        GoalStatus.SUCCEEDED,
        GoalStatus.ABORTED,
        GoalStatus.REJECTED,
        GoalStatus.PREEMPTED,
        GoalStatus.RECALLED,
        GoalStatus.LOST,
    }


def _status_name(state: int) -> str:
    from actionlib_msgs.msg import GoalStatus

    names = {getattr(GoalStatus, n): n for n in dir(GoalStatus) if n.isupper()}
    return names.get(state, str(state))


class RosBackend:
    """The Backend of explore.exploration over the ROS graph (simulated or real)."""

    def __init__(self, p: dict[str, Any]) -> None:
        import actionlib
        import rospy
        import tf2_ros
        from actionlib_msgs.msg import GoalStatusArray
        from geometry_msgs.msg import PoseStamped
        from move_base_msgs.msg import MoveBaseAction, MoveBaseActionResult
        from nav_msgs.msg import OccupancyGrid, Odometry
        from std_msgs.msg import String

        from explore.msg import Bumper

        self.p = p
        self.world = _core.load_world(str(config.resolve_world(p["world"]))) if p["world"] else None
        self.world_name = Path(p["world"]).stem if p["world"] else "robot"
        self.lock = threading.Lock()
        self.maps: collections.deque = collections.deque(maxlen=8)  # the latest /map messages
        # (stamp [s], x, y, yaw) of every /odom message, and the stamps of move_base results:
        # a goal's L and R count the odometry between its stamp and its result's, as a bag of
        # the run does (analyze_bag), whatever this process's lag behind the graph.
        self.odom_log: collections.deque = collections.deque(maxlen=ODOM_LOG_LEN)
        self.result_stamps: collections.deque = collections.deque(maxlen=100)
        self.bumped = False
        self.trajectory: list[tuple[float, float]] = []
        self.start_xy = (0.0, 0.0)
        self._seed = int(p["seed"])  # simulator seed of the first reset (then -1: no reseed)

        self.tf = tf2_ros.Buffer(rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        rospy.Subscriber("map", OccupancyGrid, self._on_map, queue_size=10)
        # Every message: in lockstep the graph outruns Python, and a dropped stretch of odometry
        # would shorten L and R.
        rospy.Subscriber("odom", Odometry, self._on_odom, queue_size=2000)
        rospy.Subscriber("move_base/result", MoveBaseActionResult, self._on_result, queue_size=10)
        # move_base publishes its status at a steady rate: silence means the server died.
        self.status_wall_s = time.monotonic()
        rospy.Subscriber("move_base/status", GoalStatusArray, self._on_status, queue_size=1)
        rospy.Subscriber("bumper", Bumper, self._on_bumper, queue_size=50)
        self.holds: collections.deque = collections.deque(maxlen=100)  # held scans' stamps
        if p["hold_topic"]:
            from std_msgs.msg import Header

            rospy.Subscriber(p["hold_topic"], Header, self._on_hold, queue_size=10)
        from sensor_msgs.msg import Image

        self.goal_pub = rospy.Publisher("~goal", PoseStamped, queue_size=1, latch=True)
        self.episode_pub = rospy.Publisher("~episode", String, queue_size=10)
        self.state_pub = rospy.Publisher("~state", Image, queue_size=1)
        self.q_pub = rospy.Publisher("~q_values", Image, queue_size=1)
        self.client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        deadline = time.monotonic() + p["startup_timeout_s"]
        self._wait_for_server()
        self.sim_reset = self.slam_reset = None
        self.sim_resets_slam = False
        if p["reset_services"]:
            from std_srvs.srv import Empty

            from explore.srv import ResetSim

            for name in ("/explore_sim/reset", "/explore_slam/reset"):
                try:
                    rospy.wait_for_service(name, timeout=max(1.0, deadline - time.monotonic()))
                except rospy.ROSException as e:
                    raise RuntimeError(f"service {name} did not come up: {e}") from e
            self.sim_reset = rospy.ServiceProxy("/explore_sim/reset", ResetSim)
            # A simulator that resets the SLAM within its own reset (sim_nav.launch) starts the
            # new session exactly with the episode; a second reset from here would race it.
            self.sim_resets_slam = "/explore_slam/reset" in rospy.get_param(
                "/explore_sim/reset_services", []
            )
            self.slam_reset = rospy.ServiceProxy("/explore_slam/reset", Empty)

    @staticmethod
    def _check_deadline(deadline: float, what: str) -> None:
        import rospy

        if rospy.is_shutdown():
            raise Interrupted()
        if time.monotonic() > deadline:
            raise RuntimeError(f"explore_decision: timed out waiting for {what}")

    def load_world(self, path: Path | str) -> None:
        """Switch the simulator to another world (its load_world service) and its ground truth."""
        import rospy

        from explore.srv import LoadWorld

        path = str(config.resolve_world(path))
        rospy.wait_for_service("/explore_sim/load_world", timeout=10.0)
        res = rospy.ServiceProxy("/explore_sim/load_world", LoadWorld)(path=path)
        if not res.success:
            raise RuntimeError(f"/explore_sim/load_world {path}: {res.message}")
        self.world = _core.load_world(path)
        self.world_name = Path(path).stem
        self.p["world"] = path

    # -- subscriptions -----------------------------------------------------------------------

    def _on_map(self, msg) -> None:
        with self.lock:
            self.maps.append(msg)

    def _on_odom(self, msg) -> None:
        p = msg.pose.pose
        entry = (msg.header.stamp.to_sec(), p.position.x, p.position.y, yaw_of(p.orientation))
        with self.lock:
            self.odom_log.append(entry)

    def _on_status(self, msg) -> None:
        self.status_wall_s = time.monotonic()

    def _on_result(self, msg) -> None:
        with self.lock:
            self.result_stamps.append(msg.header.stamp)

    def _on_hold(self, msg) -> None:
        with self.lock:
            self.holds.append(msg.stamp)

    def _on_bumper(self, msg) -> None:
        if msg.front or msg.rear:
            with self.lock:
                self.bumped = True

    def _on_feedback(self, fb) -> None:
        p = fb.base_position.pose.position
        with self.lock:
            self.trajectory.append((p.x, p.y))

    # -- Backend -----------------------------------------------------------------------------

    def truth_free_area_m2(self) -> float | None:
        if self.world is None or self.p["mode"] == "deploy":
            return None
        m = self.world.map
        return reachable_free_area_m2(
            m.cells, m.resolution_m, (m.origin_x_m, m.origin_y_m), self.start_xy
        )

    def completion_ratio(self) -> float | None:
        return self.world.completion_ratio if self.world is not None else None

    def step_limit(self) -> int | None:
        if self.p["step_limit"] > 0:
            return self.p["step_limit"]
        return self.world.step_limit if self.world is not None else None

    def reset(self) -> Observation:
        import rospy
        from geometry_msgs.msg import Pose2D

        if self.sim_reset is None:  # a robot: the episode starts where it stands
            return self._observe()
        with self.lock:
            old = self.maps[-1].info.map_load_time if self.maps else None
        if old is None:
            # No map seen yet: still only a session that starts after this reset, not one that
            # was mapping the world before it (the first episode's map, L and rho in parity).
            old = rospy.Time(0, max(0, rospy.Time.now().to_nsec() - 1))
        with self.lock:
            held_before = self.holds[-1] if self.holds else rospy.Time(0)
        res = self.sim_reset(mode=self.p["start_mode"], pose=Pose2D(), seed=self._seed)
        self._seed = -1  # the seed applies once, at the first reset
        if not res.success:
            raise RuntimeError(f"/explore_sim/reset failed: {res.message}")
        self.start_xy = (res.pose.x, res.pose.y)
        # A map of the new SLAM session: explore_slam stamps map_load_time with the session's
        # first scan. Reset again if none comes (a reset that raced a scan), before giving up.
        for attempt in range(3):
            if attempt > 0 or not self.sim_resets_slam:
                self.slam_reset()
            try:
                return self._observe(
                    session_after=old,
                    timeout_s=10.0 * (attempt + 1),
                    pose_at=self._hold_after(held_before),
                )
            except TimeoutError:
                rospy.logwarn("explore_decision: no map after the SLAM reset, resetting again")
        raise RuntimeError("explore_decision: explore_slam published no map after 3 resets")

    def navigate(self, goal: tuple[float, float, float]) -> tuple[NavResult, Observation]:
        import rospy
        from actionlib_msgs.msg import GoalStatus
        from geometry_msgs.msg import PoseStamped, Quaternion
        from move_base_msgs.msg import MoveBaseGoal

        target = PoseStamped()
        target.header.frame_id = self.p["map_frame"]
        target.header.stamp = rospy.Time.now()
        target.pose.position.x, target.pose.position.y = goal[0], goal[1]
        target.pose.orientation = Quaternion(0.0, 0.0, math.sin(goal[2] / 2), math.cos(goal[2] / 2))
        self.goal_pub.publish(target)
        with self.lock:
            self.bumped = False
            self.trajectory = []
        if self.p["mode"] == "deploy":
            self._wait_for_server()
        self.client.send_goal(MoveBaseGoal(target_pose=target), feedback_cb=self._on_feedback)
        finished, lost = self._wait_for_result(target.header.stamp)
        if rospy.is_shutdown():
            raise Interrupted()
        if not finished:
            # In lockstep an idle graph runs sim time far ahead of this process: a result
            # that came in time may not have been read yet.
            time.sleep(0.2)
            finished = self.client.get_state() in _done_states()
        if lost:
            rospy.logwarn("explore_decision: move_base went silent; the goal is given up")
            status, reason = "failed", "move_base lost"
        elif not finished:
            self.client.cancel_goal()
            self.client.wait_for_result(rospy.Duration(2.0))
            status, reason = "failed", "timed out"
        else:
            state = self.client.get_state()
            reason = self.client.get_goal_status_text()
            if state == GoalStatus.SUCCEEDED:
                status = "succeeded"
            else:
                status = "collision" if "collision" in reason else "failed"
                reason = f"{_status_name(state)}: {reason}"
        t_end = self._result_stamp(target.header.stamp)
        length_m, rotation_rad = self._odometry(target.header.stamp, t_end)
        with self.lock:
            if self.bumped and status != "succeeded":
                status = "collision"
            nav = NavResult(
                status,
                reason,
                length_m,
                rotation_rad,
                (t_end - target.header.stamp).to_sec(),
                list(self.trajectory),
            )
        return nav, self._observe(
            after=t_end, wait_s=self.p["map_wait_s"], pose_at=self._hold_after(t_end)
        )

    def _hold_after(self, t, timeout_s: float = 10.0):
        """The stamp of the graph's first hold after ROS time t (hold_topic), or None: no
        hold_topic, or none within timeout_s of wall time (the pose is then the latest)."""
        import rospy

        if not self.p["hold_topic"]:
            return None
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                held = [h for h in self.holds if h > t]
            if held:
                return held[0]
            time.sleep(0.002)
        rospy.logwarn(f"explore_decision: no hold on {self.p['hold_topic']}; the latest pose")
        return None

    def _wait_for_server(self) -> None:
        """Wait (wall time) for move_base: at startup, and in deploy while a respawned
        navigation starts."""
        if not wait_for_server(self.client, self.p["startup_timeout_s"]):
            self._check_deadline(0.0, "the move_base action server")
        self.status_wall_s = max(self.status_wall_s, time.monotonic())

    def _wait_for_result(self, sent) -> tuple[bool, bool]:
        """(finished, lost): the goal ended within goal_timeout_s of ROS time; deploy also
        watches the server and gives up when its status stops for server_timeout_s (wall)."""
        import rospy

        timeout = rospy.Duration(self.p["goal_timeout_s"])
        if self.p["mode"] != "deploy":
            return self.client.wait_for_result(timeout), False
        while not rospy.is_shutdown():
            if self.client.wait_for_result(rospy.Duration(0.2)):
                return True, False
            if rospy.Time.now() - sent > timeout:
                return False, False
            if time.monotonic() - self.status_wall_s > self.p["server_timeout_s"]:
                return False, True
        return False, False

    def _result_stamp(self, sent):
        """The stamp of the first move_base result at or after `sent` (what a bag shows as
        the goal's end); the current time if none arrives within a second."""
        import rospy

        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                done = [t for t in self.result_stamps if t >= sent]
            if done:
                return done[0]
            time.sleep(0.005)
        return rospy.Time.now()

    def _odometry(self, t0, t1) -> tuple[float, float]:
        """L, R between two stamps, once odometry up to t1 has been received (or a second)."""
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            with self.lock:
                if self.odom_log and self.odom_log[-1][0] >= t1.to_sec():
                    break
            time.sleep(0.005)
        with self.lock:
            poses = list(self.odom_log)
        return odometry_between(poses, t0.to_sec(), t1.to_sec())

    def _observe(
        self,
        after=None,
        wait_s: float | None = None,
        session_after=None,
        timeout_s=None,
        pose_at=None,
    ) -> Observation:
        """With after: the map that scores a goal whose result came then (map_after, wait_s
        of ROS time); with session_after: the first map of a newer SLAM session (map_load_time);
        with neither: the latest map. And the pose from tf at pose_at (a held scan), or at that
        map's time or later. TimeoutError after timeout_s of wall time."""
        import rospy

        limit = self.p["startup_timeout_s"] if timeout_s is None else timeout_s
        deadline = time.monotonic() + limit
        while True:
            with self.lock:
                maps = list(self.maps)
            msg = None
            if session_after is not None:
                msg = next((m for m in maps if m.info.map_load_time > session_after), None)
            elif after is not None:
                i = map_after(
                    [m.header.stamp.to_sec() for m in maps],
                    after.to_sec(),
                    wait_s or 0.0,
                    rospy.Time.now().to_sec(),
                )
                msg = None if i is None else maps[i]
            elif maps:
                msg = maps[-1]
            if msg is not None:
                break
            if rospy.is_shutdown():
                raise Interrupted()
            if time.monotonic() > deadline:
                raise TimeoutError(f"explore_decision: no map on /map within {limit:.0f} s")
            time.sleep(0.005)
        pose = self._pose(
            msg.header.stamp, time.monotonic() + self.p["startup_timeout_s"], at=pose_at
        )
        info = msg.info
        view = MapView(
            grid_of(msg), info.resolution, (info.origin.position.x, info.origin.position.y)
        )
        return Observation(view, pose, rospy.Time.now().to_sec())

    def _pose(self, not_before, deadline: float, at=None) -> tuple[float, float, float]:
        """map -> base at ROS time at, or the latest once it is not before not_before."""
        import rospy
        import tf2_ros

        while True:
            try:
                tf = self.tf.lookup_transform(
                    self.p["map_frame"], self.p["base_frame"], rospy.Time(0) if at is None else at
                )
                if tf.header.stamp >= not_before or at is not None:
                    t = tf.transform
                    return (t.translation.x, t.translation.y, yaw_of(t.rotation))
            except (
                tf2_ros.LookupException,
                tf2_ros.ExtrapolationException,
                tf2_ros.ConnectivityException,
            ):
                pass
            self._check_deadline(deadline, f"tf {self.p['map_frame']} -> {self.p['base_frame']}")
            time.sleep(0.005)

    def publish_episode(self, record: dict[str, Any]) -> None:
        from std_msgs.msg import String

        self.episode_pub.publish(String(json.dumps(record)))

    def publish_decision(
        self, run: Run, episode, state: np.ndarray, action: int, info: dict
    ) -> None:
        """~state as RGB (occupancy, frontier, pose) and ~q_values over the action grid."""
        if self.state_pub.get_num_connections() > 0:
            rgb = np.ascontiguousarray(np.flipud(np.moveaxis(state[:3], 0, -1)))
            self.state_pub.publish(_image(rgb, "rgb8"))
        if self.q_pub.get_num_connections() > 0:
            actions = episode.actions
            q = run.agent.q_values(state).reshape(actions.ny, actions.nx)
            self.q_pub.publish(_image(np.ascontiguousarray(np.flipud(q), np.float32), "32FC1"))


def _image(a: np.ndarray, encoding: str):
    import rospy
    from sensor_msgs.msg import Image

    msg = Image(height=a.shape[0], width=a.shape[1], encoding=encoding, is_bigendian=0)
    msg.header.stamp = rospy.Time.now()
    msg.step = a.strides[0]
    msg.data = a.tobytes()
    return msg


def main(argv: list[str] | None = None, name: str = "explore_decision", **defaults: Any) -> int:
    """Run the node; defaults replace parameter defaults (explore_frontier: policy frontier)."""
    import rospy

    rospy.init_node(name, argv=argv)
    try:
        p = read_params(defaults)
        if not p["run_dir"]:
            raise ValueError("~run_dir is required")
        overrides = {k: p[k] for k in ("network",) if p[k]}
        if p["policy"] == "d3qn" and p["mode"] != "train" and not p["checkpoint"]:
            p["checkpoint"] = str(config.SHIPPED_POLICY)
            rospy.loginfo("%s: no ~checkpoint: the shipped policy %s", name, p["checkpoint"])
        if p["checkpoint"] and p["mode"] != "train":
            # Evaluating or deploying: the network the checkpoint was trained with, acting as
            # it learnt to (an explicit ~network still wins).
            overrides = checkpoint_overrides(p["checkpoint"]) | overrides
        if p["reward"]:
            overrides["reward.kind"] = p["reward"]
        cfg = load_agent_config(p["agent_config"], **overrides)
        completion = CompletionOptions(
            min_frontier_m=p["min_frontier_m"],
            stall_decisions=p["stall_decisions"],
            stall_gain_m2=p["stall_gain_m2"],
        )
        options = RunOptions(
            run_dir=Path(p["run_dir"]),
            return_to_start=p["return_to_start"],
            completion=completion,
            mode=p["mode"],
            steps=p["steps"],
            episodes=p["episodes"],
            resume=p["resume"],
            checkpoint=Path(p["checkpoint"]) if p["checkpoint"] else None,
            checkpoint_every=p["checkpoint_every"],
            render_every=p["render_every"],
            seed=p["seed"],
        )
        backend = RosBackend(p)
        policy = None
        if p["policy"] != "d3qn":
            from explore.policies import make_baseline

            policy = make_baseline(p["policy"], p["seed"])
        run = Run(options, cfg, backend, policy)
        run.on_episode = backend.publish_episode
        run.on_decision = backend.publish_decision
        last = run.run()
        if p["mode"] == "deploy":
            rospy.loginfo(
                f"{name}: exploration done ({last['outcome'] if last else 'no episode'}); "
                f"map in {Path(p['run_dir']) / 'map.yaml'}"
            )
        if p["stay_when_done"]:
            rospy.spin()
    except Interrupted:
        return 0
    except Exception as e:  # a clear one-line reason, then a non-zero exit
        print(f"{name}: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        rospy.logfatal(f"{name}: {e}")
        return 1
    rospy.signal_shutdown("done")
    return 0
