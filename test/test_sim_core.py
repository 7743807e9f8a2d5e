"""The simulator core through explore._core, configured from config/*.yaml."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from explore import _core, config


def drive(sim: _core.Simulator, cmd: tuple[float, float, float], steps: int) -> None:
    for _ in range(steps):
        sim.set_command(_core.Twist2(*cmd))
        sim.step()


def test_options_come_from_the_config_files() -> None:
    robot = yaml.safe_load((config.CONFIG_DIR / "robot.yaml").read_text())
    opts = config.load_simulator_options()
    assert opts.robot.lidar.num_beams == robot["lidar"]["num_beams"] == 720
    assert opts.robot.footprint.length_m == pytest.approx(0.16)
    assert opts.robot.footprint.hull_length_m() == pytest.approx(0.22)
    assert opts.physics_rate_hz == pytest.approx(80.0)


def test_unknown_config_key_is_an_error(tmp_path) -> None:
    bad = tmp_path / "sim.yaml"
    bad.write_text("motion:\n  max_vel_z_mps: 1.0\n")
    with pytest.raises(ValueError, match="max_vel_z_mps"):
        config.load_simulator_options(sim_yaml=bad)


def test_same_seed_same_episode() -> None:
    runs = []
    for _ in range(2):
        sim = config.make_simulator("complex", seed=11)
        sim.reset(_core.StartMode.RANDOM, seed=11)
        drive(sim, (0.4, 0.1, 0.3), 400)
        runs.append((sim.ground_truth.x, sim.odom_pose.x, sim.scan_ranges.copy()))
    assert runs[0][0] == runs[1][0]
    assert runs[0][1] == runs[1][1]
    np.testing.assert_array_equal(runs[0][2], runs[1][2])


def test_scan_noise_and_range_limits() -> None:
    sim = config.make_simulator("simple")
    r = sim.scan_ranges
    assert r.shape == (720,)
    finite = r[np.isfinite(r)]
    assert finite.size > 600  # closed room: nearly every beam returns
    assert finite.min() >= 0.10 and finite.max() <= 10.0
    opts = config.load_simulator_options()
    opts.robot.lidar.range_noise_stddev_m = 0.0
    quiet = _core.Simulator(sim.world, opts)
    diff = r - quiet.scan_ranges
    diff = diff[np.isfinite(diff)]
    assert 0.005 < diff.std() < 0.015  # sigma 0.01 m


def test_robot_never_enters_walls_while_wandering() -> None:
    sim = config.make_simulator("complex", seed=3)
    rng = np.random.default_rng(3)
    contacts = 0
    for _ in range(60):
        cmd = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-2, 2))
        for _ in range(40):
            sim.set_command(_core.Twist2(*cmd))
            sim.step()
            contacts += sim.bumper.any()
            assert sim.pose_is_free(sim.ground_truth), sim.ground_truth
    assert contacts > 0  # random driving in a small building does hit walls


def test_bad_worlds_are_refused_with_the_file_name(tmp_path) -> None:
    yaml_path = tmp_path / "w.yaml"
    yaml_path.write_text("image: missing.png\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(_core.WorldError, match=r"w\.yaml: image .*missing\.png"):
        _core.load_world(str(yaml_path))


def test_start_pose_yaw_is_kept() -> None:
    sim = config.make_simulator("simple")
    assert abs(abs(sim.ground_truth.yaw) - math.pi) < 1e-3


def test_core_arrays_have_real_strides() -> None:
    # pybind11 < 2.12 built against NumPy 2 hands out arrays with zero strides (every element
    # reads as the first); the build must use the venv's pybind11.
    caster = _core.BoxRayCaster([_core.Box2(1.0, -5.0, 2.0, 5.0)], 0.5)
    fan = caster.cast_fan(0.0, 0.0, 0.0, -0.5, 0.1, 8, 10.0)
    assert fan.strides == (4,)
    expected = [1.0 / math.cos(-0.5 + 0.1 * i) for i in range(8)]
    np.testing.assert_allclose(fan, expected, rtol=1e-6)


def test_poses_are_copies_not_views() -> None:
    sim = config.make_simulator("simple")
    start = sim.ground_truth
    x0 = start.x
    drive(sim, (0.5, 0.0, 0.0), 80)
    assert start.x == x0  # the variable kept the start; the robot moved on
    assert sim.ground_truth.x != x0
