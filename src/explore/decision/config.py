"""Typed configuration of the decision module, read from config/agent.yaml.

Every field has a default (thesis tables 3.4/3.5 where the thesis gives a value, otherwise
chosen; config/agent.yaml says which and why). Loading is strict: a key the dataclasses do not
know is an error naming the file and the key, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

CONFIG_DIR = Path(__file__).resolve().parents[3] / "config"
AGENT_YAML = CONFIG_DIR / "agent.yaml"


@dataclass
class GridConfig:
    """How occupancy values (-1 unknown, 0..100 occupied probability in percent) are read."""

    occupied_threshold: int = 50  # value >= this is an obstacle, 0 <= value < this is free


@dataclass
class StateConfig:
    """The network input (thesis 3.3.4 (1), 4.4.3, 4.4.4)."""

    input_size_px: int = 64  # side of the square input image [px]
    window_size_m: tuple[float, float] = (12.8, 12.8)  # metric extent the input covers [m]
    # After each decision the window moves to the robot, by whole action spacings so the action
    # points stay where they were in the map frame; False: centred on the start all episode.
    window_follows_robot: bool = False
    pose_radius_m: float = 0.2  # radius of the robot's disc in the pose channel [m]
    history_channel: bool = False  # add the previous-positions channel (thesis 4.4.3)
    history_length: int = 10  # previous positions drawn in that channel
    history_radius_m: float = 0.4  # radius of each previous position's disc [m]


@dataclass
class ActionConfig:
    """The action grid (thesis 3.3.2, eq. 3.3, 3.16, 3.17) and target validity (eq. 3.10)."""

    spacing_m: float = 0.4  # T_width = T_height, distance between action points [m]
    obstacle_clearance_m: float = 0.15  # a target closer than this to an obstacle is invalid [m]
    frontier_radius_m: float = 0.4  # unknown targets this close to a frontier are valid [m]
    mask_invalid: bool = False  # mask invalid actions in act() (thesis: learn them from -1)
    # Act only on valid targets within frontier_radius_m of a frontier cell, or on every valid
    # target when none is: the agent then ranks places where the map can grow, as frontier
    # methods do, instead of also learning that goals inside explored space reveal nothing.
    # Needs mask_invalid. Off = thesis.
    frontier_targets_only: bool = False
    # A goal reached in this episode that revealed less than this is spent: not valid again
    # until the episode ends (a greedy policy on a state that did not change would pick it
    # forever). 0 = off (thesis) [nat m^2]
    spent_gain_nat_m2: float = 0.1
    # With frontier_targets_only: targets near 8-connected frontier clusters at least this long
    # (cells x resolution, as the frontier baseline's min_frontier_size_m) come first, those near
    # shorter ones only when there are none. A wall that the SLAM grid draws with gaps borders
    # unknown space no robot enters, in short frontiers. 0 = every frontier cell [m]
    frontier_min_size_m: float = 0.0
    # A goal whose navigation failed (aborted, collision) spends every action point within this
    # radius for the episode, as explore_lite blacklists failed goals (the frontier baseline's
    # blacklist_radius_m is 0.5). Training ends an episode on a failure, so only hosts that go
    # on after one see it. 0 = off (thesis) [m]
    failed_goal_radius_m: float = 0.0
    # With frontier_targets_only: targets in unknown cells (valid by frontier_radius_m) are not
    # frontier targets; behind a gap in a wall they lie where no path leads.
    frontier_targets_known: bool = False
    # Acting greedily, targets rank by Q - distance_cost_per_m x the length of the shortest path
    # to them through known free space (the planner's moves and footprint). The Q-map judges a
    # target by what lies around it: on a map larger than its receptive field it cannot see
    # how far the robot is. Learning never sees this term. 0 = off (thesis) [1/m]
    distance_cost_per_m: float = 0.0


@dataclass
class RewardConfig:
    """Rewards of eq. 3.5-3.12 and the path cost of eq. 3.7."""

    kind: str = "entropy"  # "entropy" (eq. 3.8) or "known_points" (eq. 3.9)
    k1: float = 1.0  # path cost per metre travelled, S = k1 L + k2 R [1/m]
    k2: float = 0.1275  # path cost per radian turned [1/rad]
    cell_entropy: str = "shannon"  # "shannon": -p ln p - (1-p) ln(1-p); "thesis": -p ln p
    entropy_alpha: float = 0.2  # alpha of eq. 3.8 [1/(nat m^2)]
    entropy_beta: float = 0.5  # beta of eq. 3.8 [nat m^2 per unit of S]
    known_points_gamma: float = 1.0  # gamma of eq. 3.9 (weight of the first scan's disc)
    lidar_range_m: float = 2.5  # R of eq. 3.9, effective detection range [m]
    failure_reward: float = -1.0  # eq. 3.10, 3.11
    completion_reward: float = 1.0  # eq. 3.12
    min_motion_m: float = 0.10  # a decision that moved the robot less counts as not moving [m]
    end_on_failure: bool = True  # a failure (eq. 3.10, 3.11) ends the episode (thesis 4.3.1)


@dataclass
class EpisodeConfig:
    """When an episode ends (eq. 3.12, thesis 4.4.1, 4.4.3)."""

    completion_ratio: dict[str, float] = field(
        default_factory=lambda: {"simple": 0.90, "complex": 0.85}
    )  # done when rho > this, per world name
    default_completion_ratio: float = 0.90  # for worlds not listed and without their own value
    step_limit: int = 50  # decisions per episode before truncation; a world's own limit wins


@dataclass
class LearnerConfig:
    """D3QN (table 3.4) and PER (table 3.5) hyperparameters."""

    gamma: float = 0.90  # discount factor, per decision
    # > 0: gamma also once per this many metres a step drove, gamma^(1 + L / discount_length_m)
    # (a semi-MDP discount: a long trip is discounted like the short ones it replaces, so the
    # return stops favouring few long steps); 0: per decision only, as the thesis [m]
    discount_length_m: float = 0.0
    lr: float = 0.001  # Adam learning rate
    epsilon_start: float = 0.5  # epsilon-greedy, linear decay by eq. 3.13
    epsilon_final: float = 0.05
    num_training: int = 10000  # steps over which epsilon and beta are annealed
    replay_size: int = 2000  # transitions kept
    update_steps: int = 100  # learn steps between target network copies
    batch_size: int = 32
    learning_starts: int = 32  # transitions stored before the first learn step
    learn_every: int = 1  # env steps per learn step (K of table 3.1)
    loss: str = "mse"  # "mse" (eq. 3.15) or "huber"
    grad_clip_norm: float = 10.0  # max global gradient norm; 0 disables
    per_eps: float = 1e-4  # eps_PER: priority offset so no transition is never replayed
    per_alpha: float = 0.6  # priority exponent
    per_beta_init: float = 0.4  # IS exponent, annealed to 1 by eq. 3.14


@dataclass
class AgentConfig:
    network: str = "thesis_cnn"  # a name in explore.decision.networks.NETWORKS
    seed: int = 0
    grid: GridConfig = field(default_factory=GridConfig)
    state: StateConfig = field(default_factory=StateConfig)
    actions: ActionConfig = field(default_factory=ActionConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    learner: LearnerConfig = field(default_factory=LearnerConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (tuples as lists), as JSON and checkpoints store it."""
        return _plain(dataclasses.asdict(self))

    @classmethod
    def from_dict(cls, doc: dict[str, Any], where: str = "config") -> AgentConfig:
        return _build(cls, doc, where)


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _convert(tp: Any, value: Any, where: str) -> Any:
    """value as type tp (a field annotation), or a ValueError naming where."""
    origin = typing.get_origin(tp)
    try:
        if dataclasses.is_dataclass(tp):
            return _build(tp, value, where)
        if origin is tuple:
            args = typing.get_args(tp)
            if len(value) != len(args):
                raise ValueError(f"expected {len(args)} values")
            return tuple(_convert(a, v, where) for a, v in zip(args, value, strict=True))
        if origin is dict:
            kt, vt = typing.get_args(tp)
            return {
                _convert(kt, k, where): _convert(vt, v, f"{where}.{k}") for k, v in value.items()
            }
        if tp is bool:
            if not isinstance(value, bool):
                raise ValueError("expected true or false")
            return value
        if tp is int and isinstance(value, float) and not value.is_integer():
            raise ValueError("expected an integer")
        if tp in (int, float) and isinstance(value, bool):
            raise ValueError("expected a number")
        return tp(value)
    except (TypeError, ValueError, AttributeError) as e:
        raise ValueError(f"{where}: {e} (got {value!r})") from e


def _build(cls: Any, doc: Any, where: str) -> Any:
    if not isinstance(doc, dict):
        raise ValueError(f"{where}: expected a mapping")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in doc.items():
        if key not in names:
            raise ValueError(f"{where}: unknown key '{key}'")
        kwargs[key] = _convert(hints[key], value, f"{where}.{key}")
    return cls(**kwargs)


def load_agent_config(path: Path | str = AGENT_YAML, **overrides: Any) -> AgentConfig:
    """AgentConfig from a YAML file; overrides are dotted keys, e.g. {"reward.kind": "entropy"}.

    Keys missing from the file keep their defaults; unknown keys raise ValueError naming the file.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as e:
        raise ValueError(f"{path}: {e}") from e
    set_dotted(doc, overrides)
    return AgentConfig.from_dict(doc, str(path))


def parse_setting(text: str) -> tuple[str, Any]:
    """A command line's KEY=VALUE (dotted agent.yaml key, YAML value) as (key, value);
    argparse.ArgumentTypeError otherwise, so it serves as an argparse type."""
    import argparse

    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"'{text}' is not KEY=VALUE")
    return key, yaml.safe_load(value)


def add_settings_argument(parser: Any, example: str) -> None:
    """The tools' repeatable --set KEY=VALUE (agent.yaml overrides, parse_setting), collected
    as a list of (key, value) pairs; example completes the help text."""
    parser.add_argument(
        "--set",
        action="append",
        type=parse_setting,
        default=[],
        metavar="KEY=VALUE",
        help=f"an agent.yaml value, dotted key, YAML value; repeatable. {example}",
    )


def with_overrides(cfg: AgentConfig, overrides: dict[str, Any]) -> AgentConfig:
    """cfg with dotted-key overrides applied, as load_agent_config applies them to its file."""
    doc = cfg.to_dict()
    set_dotted(doc, overrides)
    return AgentConfig.from_dict(doc, "overrides")


def set_dotted(doc: dict[str, Any], overrides: dict[str, Any]) -> None:
    """Sets each dotted key of overrides ('astar.cost_factor') in the nested mapping doc."""
    for dotted, value in overrides.items():
        node = doc
        *parents, leaf = dotted.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value


def completion_ratio(cfg: AgentConfig, world: str, world_value: float | None = None) -> float:
    """rho threshold for a world: agent.yaml's entry for it, else the world's own, else default."""
    if world in cfg.episode.completion_ratio:
        return cfg.episode.completion_ratio[world]
    if world_value is not None and world_value > 0:
        return world_value
    return cfg.episode.default_completion_ratio


def step_limit(cfg: AgentConfig, world_value: int | None = None) -> int:
    """Decisions per episode: the world's own explore.step_limit if > 0, else agent.yaml's."""
    return world_value if world_value else cfg.episode.step_limit
