"""SLAM accuracy on a real 2D laser log, scored with the relations metric of Kümmerle et al. 2009.

    slam_eval --bag FILE.bag --relations FILE.relations --json out.json [--png map.png]
    slam_eval --clf FILE.clf --relations FILE.relations --json out.json
    slam_eval --world maze --runs 6 --decisions 40 --seed 100 --json out.json

Runs the SLAM core (explore._core.slam) offline as fast as it can, gives a pose for every scan
stamp (keyframes from the optimised graph, other scans through odometry from the nearest
keyframe in time) and scores each relation t1 t2 x y yaw as
    e = rel_gt^-1 (+) (P(t1)^-1 (+) P(t2)),
reporting the mean and (population) standard deviation of |e_xy| in metres and |e_yaw| in
degrees (../shared/anchors/slam/README.md). Parameters come from config/slam.yaml, the same
file for every log and the simulator.

The relations compare laser poses by default (--relations-frame): the Freiburg relations were
made from CARMEN's corrected laser poses, and on FR079 (laser 4 cm ahead of base_link) scoring
base_link poses instead adds about 2 cm, mostly on relations where the robot turned around.

--world drives the in-process backend (simulator, SLAM and navigator, config/*.yaml with the
SLAM's from --config) instead: each run from a random start (simulator seed S + run) to
uniformly random valid goals, restarting episodes as they end, and scores the SLAM's pose
against the simulator's ground truth after every decision, the map frame aligned with the
world at each episode's start. Drift there shows what the logs' relations average away: the
maze's repeated corridors once let it grow to 0.85 m between loop closures.

Beam geometry: by default the CARMEN one (first beam at -90 degrees, 1 degree spacing for up to
181 beams, 0.5 degrees above), which is how these logs were recorded; --beam-geometry bag keeps
the converter's angle_increment = fov / (n - 1).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from explore import _core, config
from explore.ros_msgs import yaw_of

SLAM_YAML = config.SLAM_YAML
# Readings at or beyond this are "no return" in these logs (they store 81.8-81.9 m).
LOG_RANGE_MAX_M = 80.0
LOG_RANGE_MIN_M = 0.1
# A relation stamp matches a scan stamp within this (the files agree within 5 us).
STAMP_TOLERANCE_S = 1e-3


class InputError(Exception):
    """A log or relations file that cannot be used; the message names the file."""


@dataclass
class ScanLog:
    """Scans of one geometry with odometry (odom -> base) at each scan stamp."""

    stamps_s: np.ndarray  # [N] float64, seconds
    ranges_m: np.ndarray  # [N, B] float32, metres
    odom: np.ndarray  # [N, 3] float64: x, y (m), yaw (rad)
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float = LOG_RANGE_MIN_M
    range_max_m: float = LOG_RANGE_MAX_M
    sensor_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # laser in base: m, m, rad
    notes: list[str] = field(default_factory=list)

    @property
    def data_s(self) -> float:
        return float(self.stamps_s[-1] - self.stamps_s[0]) if len(self.stamps_s) > 1 else 0.0


# --- SE(2) on arrays of (x, y, yaw) rows ---------------------------------------------------------


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a (+) b row by row: b expressed in the frame of a."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    return np.stack(
        [
            a[:, 0] + c * b[:, 0] - s * b[:, 1],
            a[:, 1] + s * b[:, 0] + c * b[:, 1],
            wrap(a[:, 2] + b[:, 2]),
        ],
        axis=1,
    )


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a^-1 (+) b row by row: b in the frame of a."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap(b[:, 2] - a[:, 2])], axis=1)


# --- relations ------------------------------------------------------------------------------------


def read_relations(path: Path) -> np.ndarray:
    """Relations as [M, 5] rows t1, t2, x, y, yaw (columns z, roll, pitch are ignored)."""
    rows = []
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}") from e
    for n, line in enumerate(lines, 1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        if len(parts) < 8:
            raise InputError(f"{path}:{n}: expected 't1 t2 x y z roll pitch yaw'")
        v = [float(p) for p in parts[:8]]
        rows.append((v[0], v[1], v[2], v[3], v[7]))
    if not rows:
        raise InputError(f"{path}: no relations")
    return np.asarray(rows, dtype=np.float64)


def match_stamps(stamps_s: np.ndarray, query_s: np.ndarray, tol_s: float) -> np.ndarray:
    """Index of the scan nearest to each query stamp, -1 where none lies within tol_s."""
    order = np.argsort(stamps_s, kind="stable")
    sorted_s = stamps_s[order]
    i = np.clip(np.searchsorted(sorted_s, query_s), 1, len(sorted_s) - 1)
    left, right = sorted_s[i - 1], sorted_s[i]
    nearest = np.where(np.abs(query_s - left) <= np.abs(right - query_s), i - 1, i)
    if len(sorted_s) == 1:
        nearest = np.zeros_like(i)
    ok = np.abs(sorted_s[nearest] - query_s) <= tol_s
    return np.where(ok, order[nearest], -1)


def score_relations(
    stamps_s: np.ndarray, poses: np.ndarray, relations: np.ndarray, tol_s: float = STAMP_TOLERANCE_S
) -> dict[str, Any]:
    """Kümmerle relations metric of poses [N, 3] (one per scan stamp) against relations [M, 5]."""
    i1 = match_stamps(stamps_s, relations[:, 0], tol_s)
    i2 = match_stamps(stamps_s, relations[:, 1], tol_s)
    ok = (i1 >= 0) & (i2 >= 0)
    est = between(poses[i1[ok]], poses[i2[ok]])
    err = between(relations[ok][:, 2:5], est)
    trans = np.hypot(err[:, 0], err[:, 1])
    rot = np.degrees(np.abs(wrap(err[:, 2])))

    def stat(v: np.ndarray, f: Any) -> float:
        return float(f(v)) if len(v) else math.nan

    return {
        "trans_mean_m": stat(trans, np.mean),
        "trans_std_m": stat(trans, np.std),
        "rot_mean_deg": stat(rot, np.mean),
        "rot_std_deg": stat(rot, np.std),
        "trans_sq_mean_m2": stat(trans**2, np.mean),
        "rot_sq_mean_deg2": stat(rot**2, np.mean),
        "trans_max_m": stat(trans, np.max),
        "relations_scored": int(ok.sum()),
        "relations_total": len(relations),
    }


# --- readers --------------------------------------------------------------------------------------


def carmen_geometry(num_beams: int) -> tuple[float, float]:
    """(angle_min, angle_increment) in radians of a CARMEN 180-degree scan of num_beams."""
    step_deg = 1.0 if num_beams <= 181 else 0.5
    return -math.pi / 2.0, math.radians(step_deg)


def read_clf(path: Path, max_scans: int | None = None) -> ScanLog:
    """FLASER lines of an (old-format) CARMEN log: ranges, odometry and the ipc_timestamp."""
    stamps, ranges, odom = [], [], []
    try:
        f = Path(path).open()
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}") from e
    with f:
        for n, line in enumerate(f, 1):
            if not line.startswith("FLASER"):
                continue
            parts = line.split()
            try:
                k = int(parts[1])
                r = [float(v) for v in parts[2 : 2 + k]]
                ox, oy, oth = (float(v) for v in parts[5 + k : 8 + k])
                t = float(parts[8 + k])
            except (ValueError, IndexError) as e:
                raise InputError(f"{path}:{n}: malformed FLASER line") from e
            if ranges and len(r) != len(ranges[0]):
                raise InputError(f"{path}:{n}: {len(r)} beams, earlier lines had {len(ranges[0])}")
            stamps.append(t)
            ranges.append(r)
            odom.append((ox, oy, oth))
            if max_scans is not None and len(stamps) >= max_scans:
                break
    if not stamps:
        raise InputError(f"{path}: no FLASER scans")
    angle_min, inc = carmen_geometry(len(ranges[0]))
    return ScanLog(
        stamps_s=np.asarray(stamps),
        ranges_m=np.asarray(ranges, dtype=np.float32),
        odom=np.asarray(odom),
        angle_min_rad=angle_min,
        angle_increment_rad=inc,
        notes=[f"clf: {len(stamps)} scans of {len(ranges[0])} beams, CARMEN geometry"],
    )


def interpolate_odometry(odom_t: np.ndarray, odom: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Odometry [M, 3] at stamps odom_t, linearly interpolated at t (held at the ends)."""
    order = np.argsort(odom_t, kind="stable")
    odom_t, odom = odom_t[order], odom[order]
    yaw = np.unwrap(odom[:, 2])
    out = np.stack(
        [
            np.interp(t, odom_t, odom[:, 0]),
            np.interp(t, odom_t, odom[:, 1]),
            wrap(np.interp(t, odom_t, yaw)),
        ],
        axis=1,
    )
    return out


def read_bag(path: Path, max_scans: int | None = None, geometry: str = "carmen") -> ScanLog:
    """/scan, /odom and /tf_static (base_link -> laser) of a ROS 1 bag, read with rosbags."""
    from rosbags.rosbag1 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    if not Path(path).is_file():
        raise InputError(f"{path}: no such file")
    store = get_typestore(Stores.ROS1_NOETIC)
    stamps: list[float] = []
    ranges: list[np.ndarray] = []
    odom_t: list[float] = []
    odom: list[tuple[float, float, float]] = []
    scan_info: Any = None
    sensor = (0.0, 0.0, 0.0)
    try:
        reader = Reader(path)
        reader.open()
    except Exception as e:  # rosbags raises its own ReaderError for damaged or foreign files
        raise InputError(f"{path}: not a readable ROS 1 bag ({e})") from e
    try:
        conns = [c for c in reader.connections if c.topic in ("/scan", "/odom", "/tf_static")]
        if not any(c.topic == "/scan" for c in conns):
            raise InputError(f"{path}: no /scan topic")
        for c in conns:
            if c.topic == "/tf_static" and c.msgtype not in store.fielddefs:
                store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        for c, _, raw in reader.messages(connections=conns):
            msg = store.deserialize_ros1(raw, c.msgtype)
            if c.topic == "/scan":
                if max_scans is not None and len(stamps) >= max_scans:
                    continue
                stamps.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
                ranges.append(np.asarray(msg.ranges, dtype=np.float32))
                scan_info = scan_info or msg
            elif c.topic == "/odom":
                odom_t.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
                p = msg.pose.pose
                odom.append((p.position.x, p.position.y, yaw_of(p.orientation)))
            else:
                for tf in msg.transforms:
                    if tf.child_frame_id.lstrip("/") in ("laser", "laser_link", "base_laser"):
                        tr = tf.transform
                        sensor = (tr.translation.x, tr.translation.y, yaw_of(tr.rotation))
    finally:
        reader.close()
    if not stamps:
        raise InputError(f"{path}: no scans on /scan")
    if len(odom_t) < 2:
        raise InputError(f"{path}: fewer than two /odom messages")
    beams = {len(r) for r in ranges}
    if len(beams) != 1:
        raise InputError(f"{path}: scans of different beam counts {sorted(beams)}")
    n = beams.pop()
    stamps_a = np.asarray(stamps)
    notes = [f"bag: {len(stamps)} scans of {n} beams, {len(odom_t)} odometry messages"]
    fov = scan_info.angle_max - scan_info.angle_min
    if geometry == "carmen" and abs(fov - math.pi) < 0.01:
        angle_min, inc = carmen_geometry(n)
        notes.append(f"CARMEN beam geometry: -90 deg + {math.degrees(inc):.2f} deg steps")
    else:
        angle_min, inc = scan_info.angle_min, scan_info.angle_increment
        notes.append(f"bag beam geometry: {math.degrees(inc):.4f} deg steps")
    return ScanLog(
        stamps_s=stamps_a,
        ranges_m=np.stack(ranges),
        odom=interpolate_odometry(np.asarray(odom_t), np.asarray(odom), stamps_a),
        angle_min_rad=float(angle_min),
        angle_increment_rad=float(inc),
        range_min_m=float(scan_info.range_min),
        range_max_m=float(scan_info.range_max),
        sensor_pose=sensor,
        notes=notes,
    )


# --- running the core -----------------------------------------------------------------------------


load_slam_options = config.load_slam_options


def poses_for_scans(
    kf_stamps: np.ndarray,
    kf_poses: np.ndarray,
    kf_odom: np.ndarray,
    stamps_s: np.ndarray,
    odom: np.ndarray,
    mode: str = "blend",
) -> np.ndarray:
    """Map pose of every scan from the keyframes around it in time and the odometry in between.

    nearest: the nearest keyframe composed with the odometry from it. blend: the same from the
    keyframe before and the one after, weighted by time, so the odometry drift between two
    keyframes is shared out instead of piling up towards the next one.
    """
    if len(kf_stamps) == 1:
        return compose(kf_poses[[0] * len(stamps_s)], between(kf_odom[[0] * len(stamps_s)], odom))
    i = np.clip(np.searchsorted(kf_stamps, stamps_s), 1, len(kf_stamps) - 1)
    a, b = i - 1, i
    from_a = compose(kf_poses[a], between(kf_odom[a], odom))
    from_b = compose(kf_poses[b], between(kf_odom[b], odom))
    w = np.clip((stamps_s - kf_stamps[a]) / np.maximum(kf_stamps[b] - kf_stamps[a], 1e-9), 0, 1)
    if mode == "nearest":
        return np.where((w <= 0.5)[:, None], from_a, from_b)
    xy = (1.0 - w)[:, None] * from_a[:, :2] + w[:, None] * from_b[:, :2]
    yaw = from_a[:, 2] + w * wrap(from_b[:, 2] - from_a[:, 2])
    return np.concatenate([xy, wrap(yaw)[:, None]], axis=1)


def run_slam(
    log: ScanLog, options: Any, chunk: int = 500, quiet: bool = False, mode: str = "tracked"
) -> dict[str, Any]:
    """Feeds every scan to a fresh Slam; returns the per-scan poses, the Slam and timings.

    mode is how non-keyframe scans get their pose: tracked (the core's scan-matched pose
    relative to the latest keyframe, i.e. laser odometry), or nearest / blend (wheel odometry
    from the keyframes, see poses_for_scans).
    """
    options.sensor_pose = _core.Pose2(*log.sensor_pose)
    slam = _core.slam.Slam(options)
    n = len(log.stamps_s)
    reference = np.full(n, -1, dtype=np.int64)
    relative = np.zeros((n, 3))
    t0 = time.perf_counter()
    for start in range(0, n, chunk):
        end = min(n, start + chunk)
        _, reference[start:end], relative[start:end] = slam.add_scans(
            np.ascontiguousarray(log.stamps_s[start:end]),
            np.ascontiguousarray(log.odom[start:end]),
            np.ascontiguousarray(log.ranges_m[start:end]),
            log.angle_min_rad,
            log.angle_increment_rad,
            log.range_min_m,
            log.range_max_m,
        )
        if not quiet:
            s = slam.stats
            elapsed = time.perf_counter() - t0
            print(
                f"  {end:6d}/{n} scans  {s.keyframes:5d} keyframes  {s.loop_closures:4d} loops "
                f"({s.loop_attempts} tried)  {s.near_chain_links:5d} near links  "
                f"{s.odometry_fallbacks} odometry fallbacks  {elapsed:7.1f} s",
                flush=True,
            )
    kf_stamps = slam.keyframe_stamps()
    if len(kf_stamps) == 0:
        raise InputError("no keyframes: every scan had too few valid readings")
    kf_poses = slam.keyframe_poses()
    if mode == "tracked":
        # Scans before the first keyframe have no reference: odometry from the first keyframe.
        poses = poses_for_scans(
            kf_stamps, kf_poses, slam.keyframe_odom_poses(), log.stamps_s, log.odom, "nearest"
        )
        ok = reference >= 0
        poses[ok] = compose(kf_poses[reference[ok]], relative[ok])
    else:
        poses = poses_for_scans(
            kf_stamps, kf_poses, slam.keyframe_odom_poses(), log.stamps_s, log.odom, mode
        )
    wall_s = time.perf_counter() - t0
    return {"poses": poses, "slam": slam, "wall_s": wall_s}


def write_map_png(grid: Any, path: Path) -> None:
    """Occupancy grid as a grey PNG (white free, black occupied, grey unknown), north up."""
    from explore.render import save_map_png

    save_map_png(np.asarray(grid.cells), path)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="slam_eval",
        description="Run the SLAM core on a laser log and score it with Kümmerle relations.",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--bag", type=Path, help="ROS 1 bag with /scan, /odom (and /tf_static)")
    src.add_argument("--clf", type=Path, help="CARMEN log with FLASER lines")
    src.add_argument("--world", help="a world: drive the in-process backend instead of a log")
    p.add_argument("--runs", type=int, default=6, help="--world: runs from random starts")
    p.add_argument("--decisions", type=int, default=40, help="--world: decisions per run")
    p.add_argument("--seed", type=int, default=100, help="--world: simulator seed of run 0")
    p.add_argument("--relations", type=Path, help="ground-truth relations file")
    p.add_argument("--json", type=Path, help="write the figures here")
    p.add_argument("--png", type=Path, help="save the final occupancy map here")
    p.add_argument("--config", type=Path, default=SLAM_YAML, help="SLAM parameters (YAML)")
    p.add_argument("--map-resolution", type=float, default=0.05, help="PNG map cell [m]")
    p.add_argument("--max-scans", type=int, help="use only the first N scans")
    p.add_argument(
        "--beam-geometry",
        choices=("carmen", "bag"),
        default="carmen",
        help="beam angles of bag scans: CARMEN's spacing (default) or the bag's angle_increment",
    )
    p.add_argument(
        "--non-keyframe-poses",
        choices=("tracked", "nearest", "blend"),
        default="tracked",
        help="poses of non-keyframe scans: the core's scan-tracked pose relative to the latest "
        "keyframe (default), or wheel odometry from the nearest keyframe / from both neighbours",
    )
    p.add_argument(
        "--relations-frame",
        choices=("laser", "base"),
        default="laser",
        help="frame whose poses the relations compare: the laser's (default; CARMEN's corrected "
        "laser poses, which the Freiburg relations were made from) or base_link",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p


def simulated_pose_errors(
    world: str, slam_options: Any, runs: int, decisions: int, seed: int, quiet: bool = True
) -> dict[str, Any]:
    """SLAM pose error [m] after each of `decisions` random valid decisions in `runs` runs on
    the in-process backend (module docstring). Returns the errors per run and the SLAM's counters
    summed over the runs."""
    from explore.decision import load_agent_config
    from explore.env import CoreBackend
    from explore.exploration import Episode
    from explore.policies import RandomValidPolicy

    options = config.load_env_options()
    options.slam = slam_options
    # The SLAM's counters summed over the runs' episodes.
    totals = dict.fromkeys(
        ("keyframes", "loop_closures", "loop_rejections", "near_chain_links", "optimizations"), 0
    )
    per_run: list[list[float]] = []
    t0 = time.perf_counter()
    for r in range(runs):
        backend = CoreBackend(world, start_mode="random", seed=seed + r, options=options)
        episode = Episode(load_agent_config(), backend)
        policy = RandomValidPolicy(seed + r)
        env = backend.env
        episode.start()
        start_map, start_truth = env.pose, env.ground_truth
        errors: list[float] = []
        for k in range(decisions):
            goal = policy.goal(episode)
            _, result, _ = episode.step(0) if goal is None else episode.step_to(goal)
            # Where the SLAM should believe the robot: the true motion since the episode's
            # start applied to its start pose in the map frame.
            truth = env.ground_truth
            motion = between(
                np.array([start_truth.x, start_truth.y, start_truth.yaw]),
                np.array([truth.x, truth.y, truth.yaw]),
            )
            expected = compose(np.array([start_map.x, start_map.y, start_map.yaw]), motion)[0]
            errors.append(math.hypot(env.pose.x - expected[0], env.pose.y - expected[1]))
            ended = result.terminated or result.truncated or k == decisions - 1
            if ended:  # the SLAM's counters restart with each episode
                for c in totals:
                    totals[c] += getattr(env.slam_stats, c)
            if ended and k < decisions - 1:
                episode.start()
                start_map, start_truth = env.pose, env.ground_truth
        per_run.append(errors)
        if not quiet:
            print(f"run {r}: mean {np.mean(errors):.3f} m, max {max(errors):.3f} m", flush=True)
    every = np.concatenate([np.asarray(e) for e in per_run])
    return {
        "world": world,
        "runs": runs,
        "decisions": decisions,
        "seed": seed,
        "error_mean_m": float(every.mean()),
        "error_p95_m": float(np.percentile(every, 95)),
        "error_max_m": float(every.max()),
        "error_max_per_run_m": [max(e) for e in per_run],
        "wall_s": time.perf_counter() - t0,
        **totals,
    }


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.world:
        try:
            result = simulated_pose_errors(
                args.world,
                load_slam_options(args.config),
                args.runs,
                args.decisions,
                args.seed,
                quiet=args.quiet,
            )
        except (OSError, ValueError, RuntimeError) as e:
            print(f"slam_eval: {e}", file=sys.stderr)
            return 2
        print(
            f"{args.world}: SLAM pose error over {args.runs} x {args.decisions} decisions: mean "
            f"{result['error_mean_m']:.3f} m, p95 {result['error_p95_m']:.3f} m, max per run "
            + " ".join(f"{e:.2f}" for e in result["error_max_per_run_m"])
            + f" m; {result['loop_closures']} loops, {result['loop_rejections']} refused,"
            f" {result['optimizations']} optimisations, wall {result['wall_s']:.0f} s"
        )
        if args.json:
            args.json.write_text(json.dumps(result, indent=2) + "\n")
            print(f"figures written to {args.json}")
        return 0
    try:
        options = load_slam_options(args.config)
        relations = read_relations(args.relations) if args.relations else None
        t_read = time.perf_counter()
        if args.bag:
            log = read_bag(args.bag, args.max_scans, args.beam_geometry)
        else:
            log = read_clf(args.clf, args.max_scans)
        read_s = time.perf_counter() - t_read
        for note in log.notes:
            print(note)
        print(f"read in {read_s:.1f} s; {log.data_s:.1f} s of data; running SLAM", flush=True)
        out = run_slam(log, options, quiet=args.quiet, mode=args.non_keyframe_poses)
    except (InputError, ValueError) as e:
        print(f"slam_eval: {e}", file=sys.stderr)
        return 2
    slam = out["slam"]
    stats = slam.stats
    result: dict[str, Any] = {}
    if relations is not None:
        poses = out["poses"]
        if args.relations_frame == "laser":
            sensor = np.asarray(log.sensor_pose, dtype=float)
            poses = compose(poses, np.tile(sensor, (len(poses), 1)))
        result.update(score_relations(log.stamps_s, poses, relations))
    result.update(
        {
            "wall_s": out["wall_s"],
            "data_s": log.data_s,
            "realtime_factor": log.data_s / out["wall_s"] if out["wall_s"] > 0 else math.inf,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "read_s": read_s,
            "scans": len(log.stamps_s),
            "keyframes": stats.keyframes,
            "loop_closures": stats.loop_closures,
            "loop_attempts": stats.loop_attempts,
            "loop_rejections": stats.loop_rejections,
            "near_chain_links": stats.near_chain_links,
            "odometry_fallbacks": stats.odometry_fallbacks,
            "wide_sequential_matches": stats.wide_sequential_matches,
            "tracking_fallbacks": stats.tracking_fallbacks,
            "non_keyframe_poses": args.non_keyframe_poses,
            "relations_frame": args.relations_frame,
            "sensor_pose": list(log.sensor_pose),
            "optimizations": stats.optimizations,
            "local_map_builds": stats.local_map_builds,
            # Wall time by SLAM stage (profiling; the SLAM's own timers).
            "stage_s": {
                k: getattr(stats, f"{k}_s")
                for k in ("tracking", "sequential", "near_chain", "loop", "optimize", "local_map")
            },
        }
    )
    if relations is not None:
        print(
            f"relations {result['relations_scored']}/{result['relations_total']}: "
            f"trans {result['trans_mean_m']:.4f} +- {result['trans_std_m']:.4f} m, "
            f"rot {result['rot_mean_deg']:.3f} +- {result['rot_std_deg']:.3f} deg"
        )
    print(
        f"wall {result['wall_s']:.1f} s for {result['data_s']:.1f} s of data "
        f"({result['realtime_factor']:.1f}x real time), peak RSS {result['peak_rss_mb']:.0f} MB"
    )
    if args.png:
        write_map_png(slam.build_map(args.map_resolution), args.png)
        print(f"map written to {args.png}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
        print(f"figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
