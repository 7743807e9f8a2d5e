"""When a robot's exploration is done, from its map alone (no ground truth on a robot).

Done when either
- no reachable frontier is left: no frontier cluster of at least min_frontier_m (as the
  frontier baseline counts them) whose goal cell lies farther than blacklist_radius_m from every
  place where navigation failed failures_to_blacklist times this episode (one failure can be
  passing: a navigation or SLAM node restarting); or
- the known area stopped growing: less than stall_gain_m2 more known cells over the last
  stall_decisions decisions (a policy that keeps choosing goals that reveal nothing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from explore.exploration import Episode
from explore.policies import find_frontiers


@dataclass
class CompletionOptions:
    min_frontier_m: float = 0.75  # shorter frontier clusters do not count (explore_lite) [m]
    blacklist_radius_m: float = 0.5  # a frontier this close to a failed place is unreachable [m]
    failures_to_blacklist: int = 2  # goal failures near a place that make it unreachable
    stall_decisions: int = 5  # window of the growth rule [decisions]
    stall_gain_m2: float = 0.5  # known area must grow at least this much over the window [m^2]

    def __post_init__(self) -> None:
        if self.stall_decisions < 1:
            raise ValueError("stall_decisions must be >= 1")
        if self.min_frontier_m < 0 or self.blacklist_radius_m < 0 or self.stall_gain_m2 < 0:
            raise ValueError("completion distances and areas must be >= 0")


class MapCompletion:
    """Tracks one episode; update() after each decision returns why it is done, or None."""

    def __init__(self, options: CompletionOptions | None = None) -> None:
        self.o = options or CompletionOptions()
        self.reset()

    def reset(self) -> None:
        self.known_m2: list[float] = []
        self.failed: list[tuple[float, float]] = []

    def update(self, episode: Episode, info: dict | None = None) -> str | None:
        """'no_frontier', 'stalled' or None, after a decision with its info (goal, nav)."""
        m = episode.obs.map
        self.known_m2.append(float(np.count_nonzero(m.grid >= 0)) * m.resolution_m**2)
        if info is not None and info.get("target") == "valid" and info.get("nav") != "succeeded":
            self.failed.append(tuple(info["goal"][:2]))
        n = self.o.stall_decisions
        if (
            len(self.known_m2) > n
            and self.known_m2[-1] - self.known_m2[-1 - n] < self.o.stall_gain_m2
        ):
            return "stalled"
        r = self.o.blacklist_radius_m

        def unreachable(xy: tuple[float, float]) -> bool:
            near = sum(math.hypot(xy[0] - x, xy[1] - y) < r for x, y in self.failed)
            return near >= self.o.failures_to_blacklist

        reachable = [
            f
            for f in find_frontiers(episode)
            if f.size_m >= self.o.min_frontier_m and not unreachable(f.goal_xy)
        ]
        return None if reachable else "no_frontier"
