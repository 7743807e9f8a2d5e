#!/usr/bin/env python3
"""rostest: one scripted episode on `complex` through the ROS graph (RosBackend of the decision
node) and through the in-process core (CoreBackend): the same targets and outcomes at every step,
final rho and path length close."""

from __future__ import annotations

import unittest

import rospy
import rostest

from explore import config
from explore.decision import load_agent_config
from explore.env import CoreBackend
from explore.exploration import Episode
from explore.nodes.decision import PARAMS, RosBackend

# Goal points (map frame: the start pose, x ahead) that are valid when chosen on `complex`.
POINTS = [(2.6, 0.6), (4.2, 1.4), (6.2, 1.8), (2.6, -0.2), (0.6, 0.2)]


def play(episode: Episode) -> list[dict]:
    episode.start()
    steps = [{"rho": episode.rho(), "path_length_m": 0.0, "outcome": "start", "target": "-"}]
    for x, y in POINTS:
        _, result, info = episode.step(episode.actions.index(x, y))
        steps.append(info)
        if result.terminated or result.truncated:
            break
    return steps


class ParityTest(unittest.TestCase):
    def test_same_episode_on_both_backends(self) -> None:
        rospy.init_node("parity_test")
        cfg = load_agent_config()
        params = {k: d for k, (d, _) in PARAMS.items()}
        params |= {"world": str(config.resolve_world("complex")), "seed": 0}
        params["hold_topic"] = "/explore_nav/holding"  # parity.test holds between goals
        ros = play(Episode(cfg, RosBackend(params)))
        options = config.load_env_options()
        options.nav.astar.goal_clearance_m = 0.0  # as parity.test sets for explore_nav
        # parity_explored.test ends goals whose surroundings a map shows explored.
        explored_radius_m = rospy.get_param("/explore_nav/explored_goal_radius_m", 0.0)
        options.nav.explored_goal_radius_m = explored_radius_m
        core = play(Episode(cfg, CoreBackend("complex", seed=0, options=options)))
        for i, (r, c) in enumerate(zip(ros, core, strict=False)):
            print(
                f"step {i}: ros {r['target']}/{r['outcome']} rho {r['rho']:.3f} "
                f"L {r['path_length_m']:.2f} | core {c['target']}/{c['outcome']} "
                f"rho {c['rho']:.3f} L {c['path_length_m']:.2f}"
            )
        self.assertEqual(len(ros), len(core))
        self.assertGreaterEqual(len(ros), 4, "the scripted episode ended early")
        for r, c in zip(ros, core, strict=True):
            self.assertEqual((r["target"], r["outcome"]), (c["target"], c["outcome"]))
        # A difference of the control loop shows at every goal (the ROS graph once drove 6-26%
        # farther on stale odometry), so the median goal's path must agree within 5%, the whole
        # path within 5% and the final rho within 0.02, the figures. The graph's episode
        # is the same in every run (8 of 8: 13.78 m, rho 0.795); the core's differs from it by
        # float rounding only (tf's quaternions, nanosecond stamps), which the episode amplifies:
        # a replan 1.1 s into the first goal takes a path a cell shorter (the core drove that
        # goal 3.22 m, the graph 2.78 m), and a change of 1e-7 rad in the beam angles moved the
        # core's final rho by 0.016. Such a change can move this comparison past its bounds.
        ratios = sorted(
            (r["path_length_m"] - rp["path_length_m"]) / (c["path_length_m"] - cp["path_length_m"])
            for rp, r, cp, c in zip(ros, ros[1:], core, core[1:], strict=False)
            if c["path_length_m"] - cp["path_length_m"] > 0.1  # goals the core drove to
        )
        self.assertTrue(ratios, "no goal was driven to")
        median = ratios[len(ratios) // 2]
        self.assertAlmostEqual(median, 1.0, delta=0.05, msg=f"per-goal path ratios {ratios}")
        self.assertAlmostEqual(
            ros[-1]["path_length_m"],
            core[-1]["path_length_m"],
            delta=0.05 * core[-1]["path_length_m"],
        )
        self.assertAlmostEqual(ros[-1]["rho"], core[-1]["rho"], delta=0.02)
        if explored_radius_m > 0:
            for side in (ros, core):
                self.assertIn("target explored", [s.get("nav_reason") for s in side])


if __name__ == "__main__":
    rostest.rosrun("explore", "backend_parity", ParityTest)
