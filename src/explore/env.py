"""The in-process backend (DESIGN.md "two backends, one core") and its gymnasium API.

`CoreBackend` is the `explore.exploration.Backend` over `explore._core.ExploreEnv`: the same C++
simulator, SLAM, costmap, A* and TEB as the ROS graph, stepped directly with the rates, rules
and timeouts of train.launch in lockstep (see include/explore/env/explore_env.hpp), configured
from the same config/*.yaml. A decision releases the GIL for its whole duration, so backends on
several threads step in parallel.

`ExploreEnv` wraps a backend and `explore.exploration.Episode` as a `gymnasium.Env`:

    env = ExploreEnv("simple", seed=0)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    info["rho"], info["path_cost"], info["efficiency"]

Observations are the uint8 state images [C, n, n] of explore.decision.state, actions the goal
points of explore.decision.actions, rewards those of explore.decision.rewards: the learner and
the training loop (explore.training) are the same for both backends.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from explore import _core, config
from explore.decision import AgentConfig, load_agent_config, state_shape
from explore.exploration import (
    Episode,
    MapView,
    NavResult,
    Observation,
    n_actions,
    reachable_free_area_m2,
)

START_MODES = {
    "": _core.StartMode.WORLD_DEFAULT,
    "fixed": _core.StartMode.FIXED,
    "list": _core.StartMode.LIST,
    "random": _core.StartMode.RANDOM,
}


def map_view(m: _core.GridMap) -> MapView:
    return MapView(m.cells, m.resolution_m, (m.origin_x_m, m.origin_y_m))


class CoreBackend:
    """Backend over the C++ environment. start_mode as the simulator's reset ('' world default,
    list, random); seed seeds the simulator (noise, random starts) once, at the first reset."""

    def __init__(
        self,
        world: str | Path = "simple",
        start_mode: str = "",
        seed: int = 0,
        ground_truth: bool = True,
        options: _core.ExploreEnvOptions | None = None,
    ) -> None:
        if start_mode not in START_MODES:
            raise ValueError(f"start_mode must be one of {sorted(START_MODES)}, not '{start_mode}'")
        self.start_mode = START_MODES[start_mode]
        self.ground_truth = ground_truth
        # Read once: a long run keeps the configuration it started with, whatever happens to
        # the YAML files meanwhile.
        self.options = options if options is not None else config.load_env_options()
        self._load(config.resolve_world(world))
        self._seed: int | None = seed
        self._truth_area: float | None = None

    def _load(self, path: Path) -> None:
        self.world = _core.load_world(str(path))
        self.world_name = path.stem
        self.env = _core.ExploreEnv(self.world, self.options)

    def reseed(self, seed: int) -> None:
        """Reseed the simulator (noise, random starts) at the next reset."""
        self._seed = seed

    def _observe(self) -> Observation:
        return Observation(map_view(self.env.map), _pose(self.env.pose), self.env.time_s)

    def reset(self) -> Observation:
        seed, self._seed = (-1 if self._seed is None else self._seed), None
        start = self.env.reset(self.start_mode, _core.Pose2(), seed)
        if self.ground_truth:
            m = self.world.map
            self._truth_area = reachable_free_area_m2(
                m.cells, m.resolution_m, (m.origin_x_m, m.origin_y_m), (start.x, start.y)
            )
        return self._observe()

    def navigate(self, goal: tuple[float, float, float]) -> tuple[NavResult, Observation]:
        out = self.env.navigate(_core.Pose2(*goal))
        nav = NavResult(
            out.status,
            out.reason,
            out.length_m,
            out.rotation_rad,
            out.duration_s,
            [tuple(p) for p in out.trajectory],
        )
        return nav, self._observe()

    def truth_free_area_m2(self) -> float | None:
        return self._truth_area

    def completion_ratio(self) -> float | None:
        return self.world.completion_ratio

    def step_limit(self) -> int | None:
        return self.world.step_limit


class WorldSetBackend(CoreBackend):
    """A CoreBackend that draws its world from a set at every reset (seeded), for training on
    many buildings (config.resolve_worlds: a folder, or generated seeds 'gen:A:B')."""

    def __init__(
        self,
        worlds: Sequence[Path],
        start_mode: str = "random",
        seed: int = 0,
        options: _core.ExploreEnvOptions | None = None,
    ) -> None:
        if not worlds:
            raise ValueError("WorldSetBackend: no worlds")
        self.worlds = worlds
        self.rng = np.random.default_rng(seed)
        self._episode_seed = seed
        super().__init__(self._draw(), start_mode, seed, True, options)

    def _draw(self) -> Path:
        return self.worlds[int(self.rng.integers(len(self.worlds)))]

    def reset(self) -> Observation:
        if len(self.worlds) > 1:
            self._load(self._draw())
            # A fresh environment starts unseeded: give each episode its own simulator seed.
            self._episode_seed += 1
            self.reseed(self._episode_seed)
        return super().reset()


def _pose(p: _core.Pose2) -> tuple[float, float, float]:
    return (p.x, p.y, p.yaw)


class ExploreEnv(gym.Env):
    """gymnasium.Env over a backend (default: CoreBackend on `world`); see the module docstring.

    info of step: rho, path_cost (S so far), efficiency (eta so far), path_length_m,
    rotation_rad, outcome, target, nav, goal, collision, sim_time_s.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        world: str | Path = "simple",
        cfg: AgentConfig | None = None,
        start_mode: str = "",
        seed: int = 0,
        backend: Any = None,
    ) -> None:
        self.cfg = cfg or load_agent_config()
        self.backend = backend or CoreBackend(world, start_mode=start_mode, seed=seed)
        self.episode = Episode(self.cfg, self.backend)
        self.observation_space = gym.spaces.Box(0, 255, state_shape(self.cfg), np.uint8)
        self.action_space = gym.spaces.Discrete(n_actions(self.cfg), seed=seed)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None and isinstance(self.backend, CoreBackend):
            self.backend.reseed(seed)
        return self.episode.start(), {"rho": self.episode.rho()}

    def step(self, action: int):
        state, result, info = self.episode.step(int(action))
        return state, result.reward, result.terminated, result.truncated, info
