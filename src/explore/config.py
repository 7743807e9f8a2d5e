"""Reads config/*.yaml into the C++ core's option structs, the same files the ROS nodes load.

Keys equal the struct fields (units in the names), so a key the core does not know is an error
rather than silently ignored.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from explore import _core

PACKAGE_DIR = Path(__file__).resolve().parents[2]
CONFIG_DIR = PACKAGE_DIR / "config"
# The policy d3qn runs when evaluating or deploying without a checkpoint: the shipped generalist.
SHIPPED_POLICY = PACKAGE_DIR / "models" / "qmap_generalist.pt"
# The utility policy's weights when evaluating without a model file (policy_search's output).
SHIPPED_UTILITY = PACKAGE_DIR / "models" / "utility_frontier.json"
WORLDS_DIR = PACKAGE_DIR / "worlds"

# Keys of sim.yaml that only the ROS node reads (time, frames, lockstep), not the core.
_NODE_ONLY_KEYS = {
    "real_time_factor",
    "odom_rate_hz",
    "start_mode",
    "lockstep_ack_topics",
    "lockstep_command_topic",
    "reset_services",
    "lockstep_ack_timeout_s",
    "min_scan_subscribers",
    "frames",
    "fake_localization",
}
# Keys of slam.yaml that only the explore_slam node reads (the in-process backend reads the
# map ones into ExploreEnvOptions).
_SLAM_NODE_ONLY_KEYS = {
    "map_update_interval_s",
    "map_resolution_m",
    "transform_publish_period_s",
    "frames",
}
# Keys of nav.yaml that only the explore_nav node reads (ROS timing, frames, publishing).
_NAV_NODE_ONLY_KEYS = {
    "controller_frequency_hz",
    "control_on_scan",
    "costmap_publish_period_s",
    "tf_wait_s",
    "hold_between_goals",
    "hold_after_result_s",
    "map_latency_s",
    "frames",
}
SLAM_YAML = CONFIG_DIR / "slam.yaml"
NAV_YAML = CONFIG_DIR / "nav.yaml"
# Keys of robot.yaml used only by the URDF.
_URDF_ONLY_KEYS = {"wheels"}


def read_yaml(path: Path) -> dict[str, Any]:
    """A YAML mapping from path; a clear error naming the file otherwise."""
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ValueError(f"{path}: {e}") from e
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected a mapping")
    return doc


def assign_fields(target: Any, values: dict[str, Any], where: str) -> None:
    """Sets the fields of a bound option struct from a YAML mapping (nested structs recurse);
    a key the struct lacks is an error naming where it came from."""
    for key, value in values.items():
        if not hasattr(target, key):
            raise ValueError(f"{where}: unknown key '{key}'")
        current = getattr(target, key)
        if isinstance(value, dict):
            assign_fields(current, value, f"{where}.{key}")
            setattr(target, key, current)
        else:
            setattr(target, key, type(current)(value))


def option_fields(source: Any) -> dict[str, Any]:
    """The fields of a bound option struct as plain JSON values, nested structs as mappings,
    anything else (an enum) as its str(): a record of the options a run was built with, for
    comparing, not for assign_fields to read back."""

    def plain(value: Any) -> Any:
        if isinstance(value, (bool, int, float, str)):
            return value
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        # A nested struct; an enum is bound in the same module but converts to int.
        if type(value).__module__.startswith("explore._core") and not hasattr(value, "__int__"):
            return option_fields(value)
        return str(value)

    return {
        key: plain(getattr(source, key))
        for key in dir(source)
        if not key.startswith("_") and not callable(getattr(source, key))
    }


def load_robot_model(path: Path = CONFIG_DIR / "robot.yaml") -> _core.RobotModel:
    """The robot's footprint and lidar from config/robot.yaml."""
    doc = {k: v for k, v in read_yaml(path).items() if k not in _URDF_ONLY_KEYS}
    model = _core.RobotModel()
    assign_fields(model, doc, str(path))
    return model


def load_simulator_options(
    sim_yaml: Path = CONFIG_DIR / "sim.yaml",
    robot_yaml: Path = CONFIG_DIR / "robot.yaml",
    **overrides: Any,
) -> _core.SimulatorOptions:
    """SimulatorOptions from config/sim.yaml and config/robot.yaml; overrides are top-level keys."""
    options = _core.SimulatorOptions()
    options.robot = load_robot_model(robot_yaml)
    doc = {k: v for k, v in read_yaml(sim_yaml).items() if k not in _NODE_ONLY_KEYS}
    doc.update(overrides)
    assign_fields(options, doc, str(sim_yaml))
    return options


def load_slam_options(path: Path = SLAM_YAML) -> Any:
    """SlamOptions from config/slam.yaml (keys equal the option fields; unknown keys are errors)."""
    options = _core.slam.SlamOptions()
    doc = {k: v for k, v in read_yaml(path).items() if k not in _SLAM_NODE_ONLY_KEYS}
    assign_fields(options, doc, str(path))
    return options


def load_navigator_options(path: Path = NAV_YAML) -> _core.NavigatorOptions:
    """NavigatorOptions from config/nav.yaml (the footprint fields follow from the robot)."""
    options = _core.NavigatorOptions()
    doc = {k: v for k, v in read_yaml(path).items() if k not in _NAV_NODE_ONLY_KEYS}
    assign_fields(options, doc, str(path))
    return options


def load_env_options(
    sim_yaml: Path = CONFIG_DIR / "sim.yaml",
    robot_yaml: Path = CONFIG_DIR / "robot.yaml",
    slam_yaml: Path = SLAM_YAML,
    nav_yaml: Path = NAV_YAML,
    nav_settings: Sequence[tuple[str, Any]] = (),
) -> _core.ExploreEnvOptions:
    """Options of the in-process backend from the same files the ROS nodes load; nav_settings:
    (dotted nav.yaml key, value) pairs on top of nav_yaml (the tools' --nav_set)."""
    o = _core.ExploreEnvOptions()
    o.sim = load_simulator_options(sim_yaml, robot_yaml)
    o.slam = load_slam_options(slam_yaml)
    o.nav = load_navigator_options(nav_yaml)
    if nav_settings:
        from explore.decision.config import set_dotted  # torch only for the tools that use it

        for dotted, value in nav_settings:
            doc: dict[str, Any] = {}
            set_dotted(doc, {dotted: value})
            assign_fields(o.nav, doc, f"--nav_set {dotted}")
    slam_doc = read_yaml(slam_yaml)
    o.map_update_interval_s = float(slam_doc.get("map_update_interval_s", o.map_update_interval_s))
    o.map_resolution_m = float(slam_doc.get("map_resolution_m", o.map_resolution_m))
    o.map_latency_s = float(read_yaml(nav_yaml).get("map_latency_s", o.map_latency_s))
    return o


def add_backend_argument(parser: Any) -> None:
    """The tools' --backend: core (the in-process stack), ros (the ROS graph) or grid
    (explore.gridsim's grid model: no physics or SLAM; quick experiments, not published
    tables)."""
    parser.add_argument(
        "--backend",
        choices=("core", "ros", "grid"),
        default="core",
        help="core: the in-process stack; ros: the ROS graph; grid: explore.gridsim's grid "
        "model (no physics or SLAM: quick experiments, not published tables)",
    )


def add_nav_settings_argument(parser: Any) -> None:
    """The tools' repeatable --nav_set KEY=VALUE (nav.yaml overrides for the in-process backend,
    parsed like --set), collected as a list of (key, value) pairs."""
    from explore.decision.config import parse_setting

    parser.add_argument(
        "--nav_set",
        action="append",
        type=parse_setting,
        default=[],
        metavar="KEY=VALUE",
        help="core and grid backends: a nav.yaml value, dotted key, YAML value; repeatable. E.g. "
        "explored_goal_radius_m=0.4 (the ROS graph takes explore_nav's parameters instead)",
    )


def resolve_world(name_or_path: str | Path) -> Path:
    """A world YAML path from a shipped world's name ('complex') or a path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml"):
        # Absolute: the path travels to nodes that roslaunch starts in another directory.
        return p.resolve()
    return WORLDS_DIR / f"{p}.yaml"


class GeneratedWorlds(Sequence):
    """The explore.world_gen buildings of a seed range as world YAML paths, each written to
    cache_dir the first time it is asked for (a training set of 10000 costs nothing up front)."""

    def __init__(self, seeds: range, cache_dir: Path) -> None:
        self.seeds, self.cache_dir = seeds, Path(cache_dir)

    def __len__(self) -> int:
        return len(self.seeds)

    def __getitem__(self, i):  # noqa: ANN001 - int or slice, as Sequence
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        seed = self.seeds[i]
        path = self.cache_dir / f"gen_{seed}.yaml"
        if not path.exists():
            from explore.world_gen import GenOptions, generate
            from explore.world_io import write_world

            o = GenOptions(seed=seed)
            image, origin, start = generate(o)
            write_world(self.cache_dir, path.stem, image, o.resolution_m, origin, [start])
        return path


def resolve_worlds(spec: str | Path, cache_dir: Path | None = None) -> Sequence[Path]:
    """World YAMLs of a world-set spec: a name or YAML (one world), a folder (its *.yaml), or
    'gen:A:B' (explore.world_gen buildings of seeds A..B-1, written on first use to cache_dir,
    default ~/.cache/explore/worlds)."""
    text = str(spec)
    if text.startswith("gen:"):
        try:
            a, b = (int(v) for v in text[4:].split(":"))
        except ValueError as e:
            raise ValueError(f"world set '{text}': expected gen:FIRST_SEED:END_SEED") from e
        if b <= a:
            raise ValueError(f"world set '{text}' is empty")
        return GeneratedWorlds(
            range(a, b), cache_dir or Path.home() / ".cache" / "explore" / "worlds"
        )
    p = Path(text)
    if p.is_dir():
        paths = sorted(p.glob("*.yaml"))
        if not paths:
            raise ValueError(f"world set {p}: no *.yaml in the folder")
        return paths
    return [resolve_world(p)]


def make_simulator(world: str | Path = "simple", **overrides: Any) -> _core.Simulator:
    """A core simulator on a world (name or YAML path) with the config/ defaults."""
    return _core.Simulator(
        _core.load_world(str(resolve_world(world))), load_simulator_options(**overrides)
    )
