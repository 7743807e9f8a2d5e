"""analyze_bag on a synthetic bag written with rosbags: sessions split by map_load_time, L and R
from odometry (reset jumps excluded), entropy reduction and eta, exact values."""

import math

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from explore.decision import load_agent_config
from explore.decision.rewards import map_information
from explore.tools import analyze_bag

STORE = get_typestore(Stores.ROS1_NOETIC)
T = STORE.types


def stamp(t: float):
    return T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(round((t % 1) * 1e9)))


def header(t: float, frame: str = "map"):
    return T["std_msgs/msg/Header"](seq=0, stamp=stamp(t), frame_id=frame)


def pose(x: float, y: float, yaw: float):
    P = T["geometry_msgs/msg/Pose"]
    return P(
        position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
        ),
    )


def grid_msg(t: float, session: float, known: int):
    cells = np.full((10, 10), -1, np.int8)
    cells.flat[:known] = 0
    info = T["nav_msgs/msg/MapMetaData"](
        map_load_time=stamp(session),
        resolution=0.1,
        width=10,
        height=10,
        origin=pose(0.0, 0.0, 0.0),
    )
    return T["nav_msgs/msg/OccupancyGrid"](header=header(t), info=info, data=cells.ravel())


def odom_msg(t: float, x: float, yaw: float):
    cov = np.zeros(36)
    return T["nav_msgs/msg/Odometry"](
        header=header(t, "odom"),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose(x, 0.0, yaw), covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](
                linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            ),
            covariance=cov,
        ),
    )


def test_sessions_motion_and_entropy_from_a_bag(tmp_path) -> None:
    path = tmp_path / "run.bag"
    with Writer(path) as w:
        maps = w.add_connection("/map", "nav_msgs/msg/OccupancyGrid", typestore=STORE)
        odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=STORE)
        msgs = [
            (1.0, maps, grid_msg(1.0, 1.0, 20)),
            (3.0, maps, grid_msg(3.0, 1.0, 50)),  # session 1: 20 -> 50 known cells
            (5.0, maps, grid_msg(5.0, 5.0, 10)),  # session 2 after a reset: 10 known
        ]
        # Session 1: 1.5 m ahead, then a quarter turn; then the reset's jump back to 0.
        for k in range(16):
            msgs.append((1.0 + 0.1 * k, odom, odom_msg(1.0 + 0.1 * k, 0.1 * k, 0.0)))
        msgs.append((2.7, odom, odom_msg(2.7, 1.5, math.pi / 2)))
        msgs.append((5.1, odom, odom_msg(5.1, 0.0, 0.0)))
        for t, conn, m in sorted(msgs, key=lambda x: x[0]):
            w.write(conn, int(t * 1e9), STORE.serialize_ros1(m, conn.msgtype))
    eps = analyze_bag.episodes_from(analyze_bag.read_bag(path), load_agent_config())
    assert len(eps) == 2
    first = eps[0]
    assert first["path_length_m"] == pytest.approx(1.5)
    assert first["rotation_rad"] == pytest.approx(math.pi / 2)
    cfg = load_agent_config()
    assert first["path_cost"] == pytest.approx(cfg.reward.k1 * 1.5 + cfg.reward.k2 * math.pi / 2)
    gained = map_information(np.zeros((1, 30), np.int8), 0.1)  # 30 cells became known free
    assert first["entropy_reduction"] == pytest.approx(gained)
    assert eps[1]["path_length_m"] == 0.0  # the reset's jump is no motion
