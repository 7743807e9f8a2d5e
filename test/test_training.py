"""The backend-agnostic episode and training run on a scripted backend with exact values:
valid targets are sent and invalid ones are not, truncation at the step limit is not
termination, rho against the reachable free area, run folders, resume and refusals."""

import json
import math

import numpy as np
import pytest

from explore.decision import AgentConfig, CheckpointError
from explore.exploration import (
    Episode,
    MapView,
    NavResult,
    Observation,
    map_after,
    odometry_between,
    reachable_free_area_m2,
)
from explore.training import Run, RunOptions

RES = 0.1


def small_cfg() -> AgentConfig:
    """A 3.2 m window at 16 px, actions every 0.4 m (8 x 8), a small learner."""
    cfg = AgentConfig()
    cfg.state.window_size_m = (3.2, 3.2)
    cfg.state.input_size_px = 16
    cfg.learner.batch_size = 4
    cfg.learner.learning_starts = 4
    cfg.episode.step_limit = 3
    return cfg


class ScriptedBackend:
    """A 3 x 3 m room (walls on the border) around the origin; the map becomes known within
    0.8 m of every pose the robot reaches, and navigation teleports it to the goal."""

    world_name = "scripted"

    def __init__(self) -> None:
        n = 30
        self.truth = np.zeros((n, n), np.int8)
        self.truth[[0, -1], :] = 100
        self.truth[:, [0, -1]] = 100
        self.origin = (-1.5, -1.5)
        self.sent: list[tuple[float, float, float]] = []

    def _observe(self, pose) -> Observation:
        ys, xs = np.mgrid[0:30, 0:30]
        cx = self.origin[0] + (xs + 0.5) * RES
        cy = self.origin[1] + (ys + 0.5) * RES
        self.known |= (cx - pose[0]) ** 2 + (cy - pose[1]) ** 2 <= 0.8**2
        grid = np.where(self.known, self.truth, -1).astype(np.int8)
        return Observation(MapView(grid, RES, self.origin), pose, float(len(self.sent)))

    def reset(self) -> Observation:
        self.known = np.zeros((30, 30), bool)
        return self._observe((0.0, 0.0, 0.0))

    def navigate(self, goal):
        self.sent.append(goal)
        length = math.hypot(goal[0], goal[1]) if len(self.sent) == 1 else 0.5
        return NavResult("succeeded", "", length, 0.0, 1.0), self._observe(goal)

    def truth_free_area_m2(self) -> float:
        return reachable_free_area_m2(self.truth, RES, self.origin, (0.0, 0.0))

    def completion_ratio(self) -> float:
        return 0.99

    def step_limit(self) -> None:
        return None


def action_at(x: float, y: float) -> int:
    """Action index of the point (x, y) of the 8 x 8 grid over [-1.6, 1.6]^2."""
    ix, iy = round((x + 1.4) / 0.4), round((y + 1.4) / 0.4)
    return iy * 8 + ix


def test_reachable_free_area_counts_the_start_region_only() -> None:
    grid = np.zeros((10, 10), np.int8)
    grid[:, 4] = 100  # a wall splits 4 free columns from 5
    assert reachable_free_area_m2(grid, 0.5, (0.0, 0.0), (0.2, 0.2)) == pytest.approx(10.0)
    assert reachable_free_area_m2(grid, 0.5, (0.0, 0.0), (4.9, 0.2)) == pytest.approx(12.5)
    # On the wall itself: the nearest free cell's region.
    assert reachable_free_area_m2(grid, 0.5, (0.0, 0.0), (2.1, 0.2)) == pytest.approx(10.0)


def test_odometry_between_counts_the_goal_span_and_skips_reset_jumps() -> None:
    poses = [
        (0.0, 0.0, 0.0, 0.0),
        (1.0, 0.3, 0.4, 0.0),  # the span starts here: the step before it does not count
        (2.0, 0.6, 0.8, math.pi / 2),
        (3.0, 5.0, 5.0, math.pi / 2),  # a jump of > 1 m: a reset, not motion
        (4.0, 5.0, 5.5, -math.pi / 2),  # a half turn either way is pi
        (5.0, 9.0, 9.0, 0.0),  # after the span
    ]
    length, rotation = odometry_between(poses, 1.0, 4.0)
    assert length == pytest.approx(0.5 + 0.5)
    assert rotation == pytest.approx(math.pi / 2 + math.pi)
    assert odometry_between(poses, 6.0, 7.0) == (0.0, 0.0)


def test_map_after_picks_the_first_map_in_the_wait_else_the_last_before() -> None:
    stamps = [1.0, 2.0, 3.6, 4.0]
    assert map_after(stamps, 2.5, 1.5) == 2  # 3.6 in (2.5, 4.0]
    assert map_after(stamps, 2.0, 1.5) == 1  # 3.6 is past the wait; the map at 2.0 is not after
    assert map_after(stamps, 4.1, 1.5) == 3  # none came in the wait: the last before
    assert map_after(stamps, 4.1, 1.5, now_s=5.0) is None  # still waiting
    assert map_after(stamps, 4.1, 1.5, now_s=5.6) == 3
    assert map_after(stamps, 0.5, 0.2) is None  # nothing before, nothing in the wait


def test_episode_sends_valid_targets_and_truncates_at_the_step_limit() -> None:
    cfg = small_cfg()
    backend = ScriptedBackend()
    ep = Episode(cfg, backend)
    s = ep.start()
    assert s.shape == (3, 16, 16)
    assert ep.truth_area_m2 == pytest.approx(28 * 28 * RES**2)

    # A target in unknown space (1.4 m away, beyond the 0.8 m seen) is not sent: -1, terminated.
    _, r, info = ep.step(action_at(1.4, 1.4))
    assert (info["target"], r.reward, r.terminated, r.truncated) == ("unknown", -1.0, True, False)
    assert backend.sent == []

    ep.start()
    for t in range(3):
        x = [0.6, -0.6, 0.2][t]
        _, r, info = ep.step(action_at(x, 0.2))
        assert info["target"] == "valid"
        assert not r.terminated
        assert r.truncated == (t == 2)  # the step limit is a time limit, not a terminal state
    sent = np.array([g[:2] for g in backend.sent])
    np.testing.assert_allclose(sent, [(0.6, 0.2), (-0.6, 0.2), (0.2, 0.2)], atol=1e-12)
    # Eq. 3.17: the first goal's yaw points from the start (0, 0) to it.
    assert backend.sent[0][2] == pytest.approx(math.atan2(0.2, 0.6))
    assert info["path_length_m"] == pytest.approx(math.hypot(0.6, 0.2) + 0.5 + 0.5)
    assert 0.0 < info["rho"] < 1.0
    assert info["efficiency"] == pytest.approx(info["entropy_reduction"] / info["path_cost"])


def make_run(tmp_path, **kw) -> Run:
    opts = RunOptions(run_dir=tmp_path / "run", tensorboard=False, progress=False, **kw)
    return Run(opts, small_cfg(), ScriptedBackend())


def test_run_writes_episode_lines_and_resumes_at_the_saved_step_count(tmp_path) -> None:
    run = make_run(tmp_path, steps=12, checkpoint_every=1)
    run.run()
    lines = [
        json.loads(x) for x in (tmp_path / "run" / "episodes.jsonl").read_text().split("\n") if x
    ]
    assert lines[-1]["decisions"] == 12
    assert [x["episode"] for x in lines] == list(range(1, len(lines) + 1))
    for key in (
        "outcome",
        "rho",
        "path_length_m",
        "rotation_rad",
        "path_cost",
        "efficiency",
        "return",
        "epsilon",
        "loss",
        "wall_time_s",
        "sim_time_s",
    ):
        assert key in lines[0]

    # A crash after the checkpoint left an extra line: resume drops it and goes on from 12.
    with open(tmp_path / "run" / "episodes.jsonl", "a") as f:
        f.write(json.dumps(lines[-1] | {"episode": len(lines) + 1}) + "\n")
    resumed = make_run(tmp_path, steps=20, resume=True)
    assert (resumed.agent.steps, resumed.episode) == (12, len(lines))
    w = resumed.agent.online.state_dict()
    assert all(
        np.array_equal(w[k].numpy(), v.numpy()) for k, v in run.agent.online.state_dict().items()
    )
    resumed.run()
    after = [
        json.loads(x) for x in (tmp_path / "run" / "episodes.jsonl").read_text().split("\n") if x
    ]
    assert [x["episode"] for x in after] == list(range(1, len(after) + 1))
    assert after[len(lines)]["decisions"] == 12 + after[len(lines)]["steps"]
    assert after[-1]["decisions"] == 20


def test_run_refuses_to_overwrite_or_resume_from_nothing(tmp_path) -> None:
    make_run(tmp_path, steps=2).run()
    with pytest.raises(FileExistsError, match="resume"):
        make_run(tmp_path, steps=4)
    with pytest.raises(CheckpointError, match="no checkpoint"):
        Run(
            RunOptions(run_dir=tmp_path / "empty", resume=True, tensorboard=False),
            small_cfg(),
            ScriptedBackend(),
        )


def test_resume_refuses_another_environment(tmp_path) -> None:
    env = {"backend": "core", "world": "simple", "options": {"nav": {"detour_factor": 0.0}}}
    make_run(tmp_path, steps=2, environment=env).run()
    other = env | {"options": {"nav": {"detour_factor": 3.0}}}
    with pytest.raises(CheckpointError, match=r"nav\.detour_factor: saved 0\.0, now 3\.0"):
        make_run(tmp_path, steps=4, resume=True, environment=other)
    # The refusal leaves the record as it was: the same environment still resumes.
    assert make_run(tmp_path, steps=4, resume=True, environment=env).agent.steps == 2
    # A host that records none (the ROS node) resumes, and the record stays for the next one.
    make_run(tmp_path, steps=4, resume=True).run()
    with pytest.raises(CheckpointError, match="detour_factor"):
        make_run(tmp_path, steps=6, resume=True, environment=other)
    # Fields the code gained since are not differences.
    newer = env | {"options": {"nav": {"detour_factor": 0.0, "added_since_m": 1.0}}}
    assert make_run(tmp_path, steps=6, resume=True, environment=newer).agent.steps == 4


def test_eval_mode_does_not_learn_or_write_checkpoints(tmp_path) -> None:
    make_run(tmp_path, steps=4).run()
    ev = Run(
        RunOptions(
            run_dir=tmp_path / "eval",
            mode="eval",
            episodes=2,
            tensorboard=False,
            progress=False,
            checkpoint=tmp_path / "run" / "checkpoint.pt",
        ),
        small_cfg(),
        ScriptedBackend(),
    )
    ev.run()
    assert ev.agent.steps == 4  # the trained agent's counter, unchanged
    assert not (tmp_path / "eval" / "checkpoint.pt").exists()
    assert len((tmp_path / "eval" / "episodes.jsonl").read_text().splitlines()) == 2


def test_a_wall_time_budget_stops_the_run_with_a_checkpoint(tmp_path) -> None:
    run = make_run(tmp_path, steps=1000)
    run.opt.wall_time_s = 1e-9  # already spent when the first decision is due
    run.run()
    assert run.agent.steps == 0 and (tmp_path / "run" / "checkpoint.pt").exists()
