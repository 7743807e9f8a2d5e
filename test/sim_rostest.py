#!/usr/bin/env python3
"""rostest of explore_sim in lockstep: scan rate in sim time, reset, bumper and walls."""

from __future__ import annotations

import math
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Pose2D, Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Header

from explore.msg import Bumper
from explore.srv import LoadWorld, ResetSim

# The simple world's right wall: centre x = 0.487, 0.15 thick, so its inner face is at 0.412.
WALL_FACE_X = 0.487 - 0.075
HULL_HALF_LENGTH = 0.11


class SimLockstepTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("sim_test")
        cls.lock = threading.Lock()
        cls.stamps: list[float] = []
        cls.truth: Odometry | None = None
        cls.odom: Odometry | None = None
        cls.bumper_front = False
        cls.bumper_stamp = -1.0
        cls.cmd = Twist()
        cls.ack = rospy.Publisher("/sim_test/scan_ack", Header, queue_size=10)
        cls.cmd_pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        rospy.Subscriber("/scan", LaserScan, cls.on_scan, queue_size=100)
        rospy.Subscriber("/ground_truth", Odometry, cls.on_truth, queue_size=100)
        rospy.Subscriber("/odom", Odometry, cls.on_odom, queue_size=100)
        rospy.Subscriber("/bumper", Bumper, cls.on_bumper, queue_size=100)
        rospy.wait_for_service("/explore_sim/reset", timeout=30)
        # The lockstep runs a test in well under a second of wall time: a /cmd_vel connection
        # that comes up 0.1 s late misses the whole drive, so the tests start once it is up.
        wall_end = time.monotonic() + 30.0
        while cls.cmd_pub.get_num_connections() < 1 or cls.ack.get_num_connections() < 1:
            if time.monotonic() > wall_end:
                raise RuntimeError("explore_sim did not subscribe to /cmd_vel and the scan ack")
            time.sleep(0.01)
        cls.reset = rospy.ServiceProxy("/explore_sim/reset", ResetSim)
        cls.load_world = rospy.ServiceProxy("/explore_sim/load_world", LoadWorld)

    @classmethod
    def on_scan(cls, msg: LaserScan) -> None:
        with cls.lock:
            cls.stamps.append(msg.header.stamp.to_sec())
            cls.last_scan = msg
        # Commands ride on the scan cadence, like a controller would in lockstep.
        cls.cmd_pub.publish(cls.cmd)
        cls.ack.publish(Header(stamp=msg.header.stamp))

    @classmethod
    def on_truth(cls, msg: Odometry) -> None:
        with cls.lock:
            cls.truth = msg
            cls.max_x = max(getattr(cls, "max_x", -1e9), msg.pose.pose.position.x)

    @classmethod
    def on_odom(cls, msg: Odometry) -> None:
        with cls.lock:
            cls.odom = msg

    @classmethod
    def on_bumper(cls, msg: Bumper) -> None:
        with cls.lock:
            if msg.front:
                cls.bumper_front = True
            cls.bumper_stamp = msg.header.stamp.to_sec()

    def wait_scans(self, n: int, timeout_s: float = 30.0) -> list[float]:
        with self.lock:
            start = len(self.stamps)
        wall_end = time.monotonic() + timeout_s
        while time.monotonic() < wall_end:
            with self.lock:
                if len(self.stamps) >= start + n:
                    return self.stamps[start : start + n]
            time.sleep(0.01)
        self.fail(f"fewer than {n} scans in {timeout_s} s")

    def wait_fresh(self, stamp: float, timeout_s: float = 10.0) -> None:
        """Waits (wall time) until /ground_truth, /odom and /bumper (sent with every scan) have
        delivered messages stamped at or after stamp: their subscriber threads may lag the scan
        thread that drives the lockstep."""
        wall_end = time.monotonic() + timeout_s
        while time.monotonic() < wall_end:
            with self.lock:
                truth, odom, bumper_stamp = self.truth, self.odom, self.bumper_stamp
            if (
                truth is not None
                and odom is not None
                and truth.header.stamp.to_sec() >= stamp - 1e-9
                and odom.header.stamp.to_sec() >= stamp - 1e-9
                and bumper_stamp >= stamp - 1e-9
            ):
                return
            time.sleep(0.01)
        self.fail(f"no /ground_truth, /odom and /bumper at {stamp} s within {timeout_s} s")

    def test_1_scans_at_the_lidar_rate_without_gaps(self) -> None:
        stamps = self.wait_scans(40)
        gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
        for g in gaps:
            self.assertAlmostEqual(g, 1.0 / 8.0, places=6)
        scan = self.last_scan
        self.assertEqual(len(scan.ranges), 720)
        self.assertEqual(scan.header.frame_id, "laser_link")
        self.assertAlmostEqual(scan.range_max, 10.0, places=5)

    def test_2_reset_puts_the_robot_at_the_pose(self) -> None:
        res = self.reset(mode="fixed", pose=Pose2D(x=-2.0, y=-0.2, theta=0.7), seed=-1)
        self.assertTrue(res.success, res.message)
        stamps = self.wait_scans(3)
        self.wait_fresh(stamps[-1])
        with self.lock:
            p = self.truth.pose.pose
        self.assertAlmostEqual(p.position.x, -2.0, places=4)
        self.assertAlmostEqual(p.position.y, -0.2, places=4)
        self.assertAlmostEqual(2.0 * math.atan2(p.orientation.z, p.orientation.w), 0.7, places=4)
        self.assertAlmostEqual(self.odom.pose.pose.position.x, 0.0, places=4)

        bad = self.reset(mode="fixed", pose=Pose2D(x=WALL_FACE_X + 0.03, y=0.0, theta=0.0), seed=-1)
        self.assertFalse(bad.success)
        self.assertIn("inside a wall", bad.message)
        rnd = self.reset(mode="random", pose=Pose2D(), seed=5)
        self.assertTrue(rnd.success, rnd.message)

    def test_3_driving_into_a_wall_raises_the_bumper_and_stops(self) -> None:
        res = self.reset(mode="fixed", pose=Pose2D(x=-0.6, y=0.0, theta=0.0), seed=-1)
        self.assertTrue(res.success, res.message)
        self.wait_scans(2)
        with self.lock:
            SimLockstepTest.max_x = -1e9
            SimLockstepTest.bumper_front = False
        SimLockstepTest.cmd = Twist()
        SimLockstepTest.cmd.linear.x = 0.6
        self.wait_scans(40)  # 5 s of sim time: enough to reach the wall 0.9 m away and push
        SimLockstepTest.cmd = Twist()
        self.wait_fresh(self.wait_scans(2)[-1])
        self.assertTrue(self.bumper_front, f"front bumper never raised (max x {self.max_x:.3f} m)")
        self.assertLessEqual(self.max_x, WALL_FACE_X - HULL_HALF_LENGTH + 1e-3)
        self.assertGreater(self.max_x, WALL_FACE_X - HULL_HALF_LENGTH - 0.02)

    def test_4_load_world_refuses_a_bad_file(self) -> None:
        res = self.load_world(path="/nonexistent/world.yaml")
        self.assertFalse(res.success)
        self.assertIn("/nonexistent/world.yaml", res.message)


if __name__ == "__main__":
    rostest.rosrun("explore", "sim_lockstep", SimLockstepTest)
