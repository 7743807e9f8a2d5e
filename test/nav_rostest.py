#!/usr/bin/env python3
"""rostest of explore_nav's move_base action: success, abort on an enclosed goal, preemption."""

from __future__ import annotations

import math
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose2D
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry

from explore.rosgraph import wait_for_server
from explore.srv import ResetSim


def goal_at(x: float, y: float, yaw: float) -> MoveBaseGoal:
    g = MoveBaseGoal()
    g.target_pose.header.frame_id = "map"
    g.target_pose.pose.position.x = x
    g.target_pose.pose.position.y = y
    g.target_pose.pose.orientation.z = math.sin(yaw / 2)
    g.target_pose.pose.orientation.w = math.cos(yaw / 2)
    return g


class NavActionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("nav_test")
        cls.client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        assert wait_for_server(cls.client, 60.0), "no move_base server"
        cls.truth: Odometry | None = None
        # Only the latest pose matters: in lockstep the simulator outruns a Python subscriber.
        rospy.Subscriber("/ground_truth", Odometry, cls.on_truth, queue_size=1)
        rospy.wait_for_service("/explore_sim/reset", timeout=30)
        cls.reset = rospy.ServiceProxy("/explore_sim/reset", ResetSim)

    @classmethod
    def on_truth(cls, msg: Odometry) -> None:
        cls.truth = msg

    def run_goal(self, goal: MoveBaseGoal, timeout_s: float = 120.0) -> int:
        """Send goal and wait for its result: timeout_s of sim time, and at least as long in
        wall time (an idle graph in lockstep runs sim time far faster than this process may
        read an instant result)."""
        self.client.send_goal(goal)
        t0, wall0 = rospy.Time.now(), time.monotonic()
        while not self.client.wait_for_result(rospy.Duration(0.5)):
            late_sim = (rospy.Time.now() - t0).to_sec() > timeout_s
            self.assertFalse(late_sim and time.monotonic() - wall0 > timeout_s, "no result")
        return self.client.get_state()

    def fresh_truth(self) -> Odometry:
        """A ground-truth message stamped after now (a wall-time wait, as for the server)."""
        now = rospy.Time.now()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            if self.truth is not None and self.truth.header.stamp >= now:
                return self.truth
            time.sleep(0.05)
        self.fail("no fresh /ground_truth")

    def test_1_reaches_a_goal_in_another_room(self) -> None:
        self.assertTrue(self.reset(mode="", pose=Pose2D(), seed=-1).success)
        # From the start (0, 0) into the lower-left room of the simple world.
        state = self.run_goal(goal_at(-4.3, -2.6, math.pi / 2))
        self.assertEqual(state, GoalStatus.SUCCEEDED, self.client.get_goal_status_text())
        p = self.fresh_truth().pose.pose
        # The goal tolerance is 0.2 m; stopping from the final approach may add a little.
        self.assertLess(math.hypot(p.position.x + 4.3, p.position.y + 2.6), 0.25)
        yaw = 2 * math.atan2(p.orientation.z, p.orientation.w)
        self.assertLess(abs(math.remainder(yaw - math.pi / 2, 2 * math.pi)), 0.25)

    def test_2_aborts_an_enclosed_goal(self) -> None:
        # Outside the building: free of walls but walled off from the robot.
        state = self.run_goal(goal_at(-5.45, -3.45, 0.0), timeout_s=60)
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("no_path", self.client.get_goal_status_text())

    def test_3_a_new_goal_preempts_the_old(self) -> None:
        self.assertTrue(self.reset(mode="", pose=Pose2D(), seed=-1).success)
        # Scans from before the teleport leave obstacles in the costmap until the next ones.
        rospy.sleep(1.0)
        # The plain ActionClient keeps a handle per goal, so the first goal's end can be read.
        client = actionlib.ActionClient("move_base", MoveBaseAction)
        self.assertTrue(wait_for_server(client, 30.0))
        first = client.send_goal(goal_at(-4.3, -2.6, 0.0))
        rospy.sleep(2.0)  # sim time: the robot is on its way
        second = client.send_goal(goal_at(-1.0, 0.0, 0.0))
        deadline = rospy.Time.now() + rospy.Duration(120)
        while second.get_goal_status() not in (GoalStatus.SUCCEEDED, GoalStatus.ABORTED):
            self.assertLess(rospy.Time.now(), deadline, "second goal never finished")
            rospy.sleep(0.1)
        self.assertEqual(
            first.get_goal_status(), GoalStatus.PREEMPTED, first.get_goal_status_text()
        )
        self.assertEqual(second.get_goal_status(), GoalStatus.SUCCEEDED)


if __name__ == "__main__":
    rostest.rosrun("explore", "nav_action", NavActionTest)
