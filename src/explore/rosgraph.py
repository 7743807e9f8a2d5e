"""Running a private ROS graph from Python tools: a roslaunch on its own master port, so tools
and tests never touch a roscore the user has running."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


def wait_for_server(client: Any, timeout_s: float) -> bool:
    """Waits up to timeout_s of wall time for an actionlib client's server; False on a timeout or
    on shutdown. Wall time because in lockstep, sim time races ahead while nothing drives the
    robot, so a ROS-time timeout can expire before a slow node has even started."""
    import rospy

    deadline = time.monotonic() + timeout_s
    while not client.wait_for_server(rospy.Duration(0.05)):
        if rospy.is_shutdown() or time.monotonic() > deadline:
            return False
    return True


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Graph:
    """A running private ROS graph: its environment and whether roslaunch is still up."""

    def __init__(self, env: dict[str, str], proc: subprocess.Popen) -> None:
        self.env = env
        self._proc = proc

    def alive(self) -> bool:
        return self._proc.poll() is None


@contextmanager
def launched(
    launch: str | Path,
    args: dict[str, object] | None = None,
    log: Path | None = None,
    startup_timeout_s: float = 60.0,
    wait_topic: str | None = "/clock",
) -> Iterator[Graph]:
    """Runs `roslaunch` on a fresh master port and points this process at it.

    launch: a launch file path, or launch XML text (written to a temporary file).
    args: roslaunch arguments (name:=value). log: where roslaunch's output goes (default: none).
    Yields the Graph; ROS_MASTER_URI is also set in os.environ for rospy, and
    restored afterwards. Waits until the master answers and wait_topic has a publisher (roslaunch
    sets every parameter, /use_sim_time included, before it starts a node, so rospy.init_node
    afterwards sees them); stops the launch with SIGINT on exit.
    """
    import rosgraph

    path = Path(launch) if not str(launch).lstrip().startswith("<") else None
    if path is None:
        tmp = Path(tempfile.mkdtemp(prefix="explore_launch_")) / "graph.launch"
        tmp.write_text(str(launch))
        path = tmp
    port = free_port()
    uri = f"http://127.0.0.1:{port}"
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOSTNAME="127.0.0.1")
    env.pop("ROS_IP", None)
    cmd = ["roslaunch", "-p", str(port), str(path)]
    cmd += [f"{k}:={v}" for k, v in (args or {}).items()]
    out = open(log, "w") if log else subprocess.DEVNULL  # noqa: SIM115 - closed below
    proc = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)
    saved = {k: os.environ.get(k) for k in ("ROS_MASTER_URI", "ROS_HOSTNAME")}
    os.environ.update(ROS_MASTER_URI=uri, ROS_HOSTNAME="127.0.0.1")
    try:
        deadline = time.monotonic() + startup_timeout_s
        master = rosgraph.Master("/explore_tool", master_uri=uri)

        def ready() -> bool:
            if not master.is_online():
                return False
            if wait_topic is None:
                return True
            return any(t == wait_topic for t, _ in master.getPublishedTopics(""))

        while not ready():
            if proc.poll() is not None:
                raise RuntimeError(f"roslaunch {path} exited with {proc.returncode} (see {log})")
            if time.monotonic() > deadline:
                raise RuntimeError(f"ROS graph on {uri} not ready after {startup_timeout_s} s")
            time.sleep(0.2)
        yield Graph(env, proc)
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        if out is not subprocess.DEVNULL:
            out.close()
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
