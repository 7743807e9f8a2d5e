"""slam_eval: the relations metric on a case with a known answer, and the log readers."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from explore.tools import slam_eval as se

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
DATA = SHARED / "anchors" / "slam"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="no ../shared/anchors/slam")


def test_compose_and_between_are_inverse() -> None:
    a = np.array([[1.0, 2.0, 0.5], [-3.0, 0.2, -2.9]])
    b = np.array([[0.3, -0.1, 0.2], [1.0, 1.0, 3.0]])
    np.testing.assert_allclose(se.between(a, se.compose(a, b)), b, atol=1e-12)


def test_relations_metric_known_answer() -> None:
    # Three scans on a straight line; the estimate puts the third 0.1 m too far and 2 degrees off.
    stamps = np.array([10.0, 11.0, 12.0])
    truth = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    est = truth.copy()
    est[2] = [2.1, 0.0, math.radians(2.0)]
    rel_gt = se.between(truth[[0, 1]], truth[[1, 2]])
    relations = np.c_[stamps[[0, 1]], stamps[[1, 2]], rel_gt]
    r = se.score_relations(stamps, est, relations)
    assert r["relations_scored"] == r["relations_total"] == 2
    assert r["trans_mean_m"] == pytest.approx(0.05)
    assert r["trans_std_m"] == pytest.approx(0.05)
    assert r["rot_mean_deg"] == pytest.approx(1.0)
    # A perfect estimate scores zero, in any global frame.
    moved = se.compose(np.tile([[5.0, -2.0, 1.0]], (3, 1)), truth)
    perfect = se.score_relations(stamps, moved, relations)
    assert perfect["trans_mean_m"] == pytest.approx(0.0, abs=1e-12)


def test_relations_error_is_expressed_in_the_first_pose() -> None:
    # rel = P(t1)^-1 (+) P(t2): a robot facing +y that moves 1 m along +y moved 1 m forward.
    stamps = np.array([0.0, 1.0])
    truth = np.array([[0.0, 0.0, math.pi / 2], [0.0, 1.0, math.pi / 2]])
    relations = np.array([[0.0, 1.0, 1.0, 0.0, 0.0]])
    r = se.score_relations(stamps, truth, relations)
    assert r["trans_mean_m"] == pytest.approx(0.0, abs=1e-12)
    # Read as a world-frame difference (0, 1), the same relation would be sqrt(2) off.
    world = np.array([[0.0, 1.0, 0.0, 1.0, 0.0]])
    assert se.score_relations(stamps, truth, world)["trans_mean_m"] == pytest.approx(math.sqrt(2))


def test_unmatched_stamps_are_not_scored() -> None:
    stamps = np.array([0.0, 1.0])
    poses = np.zeros((2, 3))
    relations = np.array([[0.0, 1.0, 0.0, 0.0, 0.0], [0.0, 1.5, 0.0, 0.0, 0.0]])
    r = se.score_relations(stamps, poses, relations)
    assert (r["relations_scored"], r["relations_total"]) == (1, 2)


def test_odometry_interpolation_unwraps_yaw() -> None:
    t = np.array([0.0, 1.0])
    odom = np.array([[0.0, 0.0, math.pi - 0.1], [1.0, 2.0, -math.pi + 0.1]])
    out = se.interpolate_odometry(t, odom, np.array([0.5]))
    np.testing.assert_allclose(out[0, :2], [0.5, 1.0])
    assert abs(abs(out[0, 2]) - math.pi) < 1e-9


def test_poses_for_scans_through_odometry() -> None:
    kf_stamps = np.array([0.0, 2.0])
    kf_odom = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    kf_poses = np.array([[10.0, 0.0, math.pi / 2], [10.0, 2.0, math.pi / 2]])
    odom = np.array([[0.5, 0.0, 0.0], [1.5, 0.0, 0.0]])
    near = se.poses_for_scans(kf_stamps, kf_poses, kf_odom, np.array([0.5, 1.5]), odom, "nearest")
    np.testing.assert_allclose(near[:, :2], [[10.0, 0.5], [10.0, 1.5]], atol=1e-12)


def test_bad_input_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert se.main(["--clf", str(tmp_path / "missing.clf")]) != 0
    assert "missing.clf" in capsys.readouterr().err
    empty = tmp_path / "empty.clf"
    empty.write_text("# nothing\n")
    assert se.main(["--clf", str(empty)]) != 0
    assert "no FLASER scans" in capsys.readouterr().err
    assert se.main(["--bag", str(tmp_path / "missing.bag")]) != 0


def test_config_loads_and_rejects_unknown_keys(tmp_path: Path) -> None:
    options = se.load_slam_options()
    assert options.keyframes.min_travel_distance_m == pytest.approx(0.2)
    assert options.loop_matcher.search_window_m == pytest.approx(4.0)
    bad = tmp_path / "slam.yaml"
    bad.write_text("keyframes:\n  min_travel_distance: 0.2\n")
    with pytest.raises(ValueError, match="min_travel_distance"):
        se.load_slam_options(bad)


@needs_data
def test_clf_reader_first_scans() -> None:
    log = se.read_clf(DATA / "mit-csail.clf", max_scans=300)
    assert log.ranges_m.shape == (300, 361)
    assert log.angle_increment_rad == pytest.approx(math.radians(0.5))
    assert np.all(np.diff(log.stamps_s) > 0)
    rel = se.read_relations(DATA / "mit-csail.relations")
    inside = rel[(rel[:, 0] <= log.stamps_s[-1]) & (rel[:, 1] <= log.stamps_s[-1])]
    r = se.score_relations(log.stamps_s, log.odom, inside)
    assert r["relations_scored"] == len(inside) > 50


@needs_data
def test_bag_reader_first_scans() -> None:
    log = se.read_bag(DATA / "fr079.orig.bag", max_scans=300)
    assert log.ranges_m.shape == (300, 360)
    assert log.sensor_pose == pytest.approx((0.04, 0.0, 0.0))
    assert log.angle_min_rad == pytest.approx(-math.pi / 2)
    assert log.odom.shape == (300, 3) and np.all(np.isfinite(log.odom))


@needs_data
def test_slam_beats_odometry_on_the_first_scans() -> None:
    log = se.read_clf(DATA / "mit-csail.clf", max_scans=400)
    rel = se.read_relations(DATA / "mit-csail.relations")
    rel = rel[(rel[:, 0] <= log.stamps_s[-1]) & (rel[:, 1] <= log.stamps_s[-1])]
    out = se.run_slam(log, se.load_slam_options(), quiet=True)
    slam = se.score_relations(log.stamps_s, out["poses"], rel)
    odom = se.score_relations(log.stamps_s, log.odom, rel)
    assert slam["relations_scored"] == len(rel)
    assert slam["trans_mean_m"] < 0.04
    assert slam["trans_mean_m"] < 0.7 * odom["trans_mean_m"]


def test_world_mode_scores_the_slam_against_ground_truth(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "simple.json"
    args = ["--world", "simple", "--runs", "1", "--decisions", "3", "--seed", "1", "--quiet"]
    assert se.main([*args, "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert len(result["error_max_per_run_m"]) == 1
    # The simple world's SLAM holds the pose to centimetres.
    assert 0.0 <= result["error_mean_m"] <= result["error_max_m"] < 0.1
    assert result["keyframes"] > 0
    assert "SLAM pose error over 1 x 3 decisions" in capsys.readouterr().out
    assert se.main(["--world", str(tmp_path / "missing.yaml"), "--runs", "1"]) == 2
