#!/usr/bin/env python3
"""rostest of explore_slam in the loop: drive a loop on `complex` (odometry drift on), then
check the map against the world (>= 95% of observed cells agree) and the ATE (<= 5 cm)."""

from __future__ import annotations

import math
import threading
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import OccupancyGrid, Odometry

from explore import _core, config
from explore.rosgraph import wait_for_server

# A loop through the complex world's rooms, world frame (x, y), back near the start.
LOOP = [(-3.0, -0.5), (-6.5, -0.5), (-6.5, -2.6), (-3.0, -2.7), (-0.5, -2.7), (0.0, -0.2)]


def yaw_of(q: object) -> float:
    return 2.0 * math.atan2(q.z, q.w)


def align_se2(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t minimising |R src + t - dst|^2 (Horn/Umeyama in 2D)."""
    ms, md = src.mean(axis=0), dst.mean(axis=0)
    h = (src - ms).T @ (dst - md)
    u, _, vt = np.linalg.svd(h)
    r = vt.T @ u.T
    if np.linalg.det(r) < 0:
        vt[1] *= -1
        r = vt.T @ u.T
    return r, md - r @ ms


class SlamLoopTest(unittest.TestCase):
    def setUp(self) -> None:
        rospy.init_node("slam_test")
        self.lock = threading.Lock()
        self.truth: dict[float, tuple[float, float, float]] = {}
        self.estimates: list[tuple[float, float, float, float]] = []
        self.map: OccupancyGrid | None = None
        rospy.Subscriber("/ground_truth", Odometry, self.on_truth, queue_size=10000)
        rospy.Subscriber("/explore_slam/pose", PoseStamped, self.on_pose, queue_size=10000)
        rospy.Subscriber("/map", OccupancyGrid, self.on_map, queue_size=1)
        self.client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        self.assertTrue(wait_for_server(self.client, 120.0))

    def on_truth(self, msg: Odometry) -> None:
        p = msg.pose.pose
        with self.lock:
            self.truth[round(msg.header.stamp.to_sec(), 4)] = (
                p.position.x,
                p.position.y,
                yaw_of(p.orientation),
            )

    def on_pose(self, msg: PoseStamped) -> None:
        p = msg.pose
        with self.lock:
            self.estimates.append(
                (msg.header.stamp.to_sec(), p.position.x, p.position.y, yaw_of(p.orientation))
            )

    def on_map(self, msg: OccupancyGrid) -> None:
        self.map = msg

    def test_loop_map_and_trajectory(self) -> None:
        deadline = rospy.Time.now() + rospy.Duration(60)
        while not self.truth and rospy.Time.now() < deadline:
            rospy.sleep(0.1)
        with self.lock:
            start = self.truth[max(self.truth)]
        # The SLAM's map frame is the robot's pose when it started.
        world_to_map = _core.Pose2(*start)
        for x, y in LOOP:
            g = _core.between(world_to_map, _core.Pose2(x, y, 0.0))
            goal = MoveBaseGoal()
            goal.target_pose.header.frame_id = "map"
            goal.target_pose.pose.position.x = g.x
            goal.target_pose.pose.position.y = g.y
            goal.target_pose.pose.orientation.z = math.sin(g.yaw / 2)
            goal.target_pose.pose.orientation.w = math.cos(g.yaw / 2)
            # This test scores the SLAM: a navigation abort (an occasional bumper contact at a
            # thin wall's end) is retried once and logged, not failed here; nav.test and
            # nav_eval judge the navigation.
            for attempt in range(2):
                self.client.send_goal(goal)
                self.assertTrue(self.client.wait_for_result(rospy.Duration(150)))
                if self.client.get_state() == GoalStatus.SUCCEEDED:
                    break
                rospy.logwarn(
                    "slam_loop: goal (%.1f, %.1f) attempt %d: %s",
                    x,
                    y,
                    attempt + 1,
                    self.client.get_goal_status_text(),
                )
        rospy.sleep(3.0)  # the last map update
        with self.lock:
            pairs = [(e, self.truth.get(round(e[0], 4))) for e in self.estimates]
        pairs = [(e, t) for e, t in pairs if t is not None]
        self.assertGreater(len(pairs), 100)
        est = np.array([[e[1], e[2]] for e, _ in pairs])
        gt = np.array([[t[0], t[1]] for _, t in pairs])
        r, t = align_se2(est, gt)
        ate = float(np.sqrt(np.mean(np.sum((est @ r.T + t - gt) ** 2, axis=1))))
        rospy.loginfo("slam_loop: ATE %.4f m over %d poses", ate, len(pairs))
        self.assertLessEqual(ate, 0.05)

        # Map agreement, with the SLAM map placed in the world by the same alignment.
        m = self.map
        self.assertIsNotNone(m)
        cells = np.array(m.data, dtype=np.int16).reshape(m.info.height, m.info.width)
        world = _core.load_world(str(config.resolve_world("complex")))
        wcells = world.map.cells
        res = m.info.resolution
        ys, xs = np.nonzero(cells >= 0)
        centres = np.column_stack(
            [
                m.info.origin.position.x + (xs + 0.5) * res,
                m.info.origin.position.y + (ys + 0.5) * res,
            ]
        )
        in_world = centres @ r.T + t
        wr = world.map.resolution_m
        wx = np.floor((in_world[:, 0] - world.map.origin_x_m) / wr).astype(int)
        wy = np.floor((in_world[:, 1] - world.map.origin_y_m) / wr).astype(int)
        inside = (wx >= 0) & (wy >= 0) & (wx < world.map.width) & (wy < world.map.height)
        # A SLAM cell is wall where the world has a wall within one SLAM cell, free where the
        # world is free at its centre (walls are thinner than a cell here, so both tolerate it).
        from scipy.ndimage import maximum_filter

        reach = max(1, int(round(res / wr)))
        wall_near = maximum_filter(wcells == 100, size=2 * reach + 1)
        slam_occ = cells[ys, xs] >= 65
        ok = np.zeros(len(xs), dtype=bool)
        wx_c, wy_c = np.clip(wx, 0, world.map.width - 1), np.clip(wy, 0, world.map.height - 1)
        ok[slam_occ] = wall_near[wy_c, wx_c][slam_occ]
        free_ok = (wcells[wy_c, wx_c] == 0) | wall_near[wy_c, wx_c]
        ok[~slam_occ] = free_ok[~slam_occ]
        ok &= inside
        agreement = float(ok.mean())
        rospy.loginfo("slam_loop: %.4f of %d observed cells agree", agreement, len(xs))
        self.assertGreaterEqual(agreement, 0.95)


if __name__ == "__main__":
    rostest.rosrun("explore", "slam_loop", SlamLoopTest)
