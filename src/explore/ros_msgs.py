"""Fields of ROS messages as plain values, for messages from rospy and from rosbags alike."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def yaw_of(q: Any) -> float:
    """Heading of a geometry_msgs/Quaternion about z [rad]."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def grid_of(msg: Any) -> np.ndarray:
    """The cells of a nav_msgs/OccupancyGrid: int8 [height, width], row 0 at the minimum y."""
    return np.asarray(msg.data, np.int8).reshape(msg.info.height, msg.info.width)
