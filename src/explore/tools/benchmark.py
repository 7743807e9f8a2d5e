"""Component speed side by side with reference libraries, measured in the same run.

    benchmark [--only lidar,sim,astar,teb,ompl,slam,per,train,env] [--json out.json] [--quick]

Each benchmark prints human-readable lines and adds one entry to the JSON document:
  lidar: our exact ray caster against pybullet's rayTestBatch on the same rays (one thread),
         with the error of each against an exact float64 reference.
  sim:   the simulator's real-time factor in-process (core_rtf) and through ROS in lockstep
         (ros_rtf), 720-beam lidar at 8 Hz, the robot driving.
  astar: our exact A* (sqrt 2 diagonals, no corner cutting) against pyastar2d (diagonal step 1,
         corner cutting) corner to corner on a 1000 x 1000 grid with 20% random obstacles and a
         400 x 400 maze; cost checked against a Dijkstra reference with our step rules, which
         also counts the cells any A* with the octile heuristic must expand (must_expand).
  teb:   milliseconds per TEB control cycle (3 m horizon) while driving among obstacles.
  ompl:  OMPL's InformedRRT* against A* + smoothing on the same costmap: time and length.
  slam:  SLAM core scans per second on simulator scans and on the Intel lab log.
  per:   our prioritized replay against cpprb: capacity 100k, batch 32, (3, 64, 64) uint8
         states, one sample + priority update per op.
  env:   the in-process backend (one environment, and one per core on threads) against the
         ROS graph, random valid goals on `complex`: sim seconds per wall second, decisions/s.
  train: train.launch on `simple` through the ROS graph: decisions per wall second and the
         real-time factor of the whole graph (simulator, SLAM, navigation, learner).
Ratios, not absolute times, are the figures to compare across machines.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from explore import _core, config
from explore.tools.bench_per import bench_per

Result = dict[str, Any]


def _best_of(fn: Callable[[], object], repeats: int) -> float:
    """Minimum wall time in seconds of fn over repeats (the least disturbed run)."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def random_box_world(
    n_boxes: int, size_m: float, seed: int
) -> list[tuple[float, float, float, float]]:
    """n_boxes axis-aligned boxes (min_x, min_y, max_x, max_y) of 0.2-1.2 m in a size_m square."""
    rng = np.random.default_rng(seed)
    boxes = []
    for _ in range(n_boxes):
        w, h = rng.uniform(0.2, 1.2, size=2)
        x, y = rng.uniform(-size_m / 2, size_m / 2 - max(w, h), size=2)
        boxes.append((float(x), float(y), float(x + w), float(y + h)))
    return boxes


def exact_ranges(boxes: np.ndarray, rays: np.ndarray, max_range: float) -> np.ndarray:
    """Reference distances by a vectorised float64 slab test of every ray against every box."""
    out = np.full(len(rays), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for start in range(0, len(rays), 2048):
            r = rays[start : start + 2048]
            ox, oy, dx, dy = (r[:, i : i + 1] for i in range(4))
            tx0, tx1 = (boxes[:, 0] - ox) / dx, (boxes[:, 2] - ox) / dx
            ty0, ty1 = (boxes[:, 1] - oy) / dy, (boxes[:, 3] - oy) / dy
            enter = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
            leave = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
            hit = (enter <= leave) & (leave >= 0)
            t = np.where(hit, np.maximum(enter, 0.0), np.inf)
            best = np.nanmin(np.where(np.isnan(t), np.inf, t), axis=1)
            out[start : start + 2048] = np.where(best <= max_range, best, np.inf)
    return out


def bench_lidar(quick: bool) -> Result:
    """Our BoxRayCaster against pybullet.rayTestBatch: 360 beams of 10 m, 200 boxes, 20 x 20 m."""
    import pybullet

    boxes = random_box_world(200, 20.0, seed=1)
    box_arr = np.array(boxes)
    caster = _core.BoxRayCaster([_core.Box2(*b) for b in boxes], 0.5)
    rng = np.random.default_rng(2)
    n_poses = 40 if quick else 200
    beams, max_range = 360, 10.0
    origins = []
    while len(origins) < n_poses:
        x, y = rng.uniform(-9.5, 9.5, size=2)
        if caster.distance_to_nearest(float(x), float(y), 0.3) >= 0.3:
            origins.append((x, y))
    angles = np.arange(beams) * (2 * math.pi / beams) - math.pi
    rays = np.array(
        [(x, y, math.cos(a), math.sin(a)) for x, y in origins for a in angles], dtype=np.float64
    )
    reference = exact_ranges(box_arr, rays, max_range)

    ours = np.empty(len(rays))

    def run_ours() -> None:
        ours[:] = caster.cast_many(rays, max_range)

    client = pybullet.connect(pybullet.DIRECT)
    try:
        for b in boxes:
            half = [(b[2] - b[0]) / 2, (b[3] - b[1]) / 2, 0.5]
            shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
            pybullet.createMultiBody(
                0, shape, basePosition=[(b[0] + b[2]) / 2, (b[1] + b[3]) / 2, 0.5]
            )
        z = 0.1
        starts = np.column_stack([rays[:, 0], rays[:, 1], np.full(len(rays), z)])
        ends = starts + np.column_stack([rays[:, 2], rays[:, 3], np.zeros(len(rays))]) * max_range
        batch = 16000  # below pybullet's per-call ray limit
        chunks = [
            (starts[i : i + batch].tolist(), ends[i : i + batch].tolist())
            for i in range(0, len(rays), batch)
        ]
        theirs = np.empty(len(rays))

        def run_pybullet() -> None:
            k = 0
            for s, e in chunks:
                for hit in pybullet.rayTestBatch(s, e, numThreads=1):
                    theirs[k] = hit[2] * max_range if hit[0] >= 0 else np.inf
                    k += 1

        repeats = 2 if quick else 5
        t_ours = _best_of(run_ours, repeats)
        t_pb = _best_of(run_pybullet, repeats)
    finally:
        pybullet.disconnect(client)

    def errors(got: np.ndarray) -> tuple[float, float, int]:
        """Max error over beams where both hit,
        fraction of beams off by more than 1 cm, and the hit/miss disagreements."""
        both = np.isfinite(reference) & np.isfinite(got)
        mismatched = int((np.isfinite(reference) != np.isfinite(got)).sum())
        err = np.abs(got[both] - reference[both])
        max_err = float(err.max()) if err.size else 0.0
        frac = float(((err > 0.01).sum() + mismatched) / len(rays))
        return max_err, frac, mismatched

    max_err, frac, mismatched = errors(ours)
    if mismatched:
        max_err = math.inf  # a beam that misses a wall is no 1 mm error
    pb_err, pb_frac, pb_mismatched = errors(theirs)
    res = {
        "rays": len(rays),
        "rays_per_s": len(rays) / t_ours,
        "pybullet_rays_per_s": len(rays) / t_pb,
        "speedup": t_pb / t_ours,
        "max_error_m": max_err,
        "beams_off_by_1cm": frac,
        "pybullet_max_error_m": pb_err,
        "pybullet_beams_off_by_1cm": pb_frac,
        "pybullet_hit_miss_disagreements": pb_mismatched,
    }
    print(
        f"lidar: {res['rays_per_s'] / 1e6:.2f} M rays/s, pybullet"
        f" {res['pybullet_rays_per_s'] / 1e6:.3f} M rays/s: speedup {res['speedup']:.1f}x"
    )
    print(
        f"lidar: max error {max_err:.2e} m; pybullet {pb_frac * 100:.2f}% of beams off by > 1 cm"
        f" ({pb_mismatched} hit where the exact test misses or the reverse)"
    )
    return res


def _drive_pattern(step: int) -> _core.Twist2:
    """A deterministic wander: speeds change every 2 s so the robot turns, strafes and bumps."""
    phase = step // 160
    rng = np.random.default_rng(phase)
    vx, vy, wz = rng.uniform(-1, 1), rng.uniform(-0.6, 0.6), rng.uniform(-2, 2)
    return _core.Twist2(float(vx), float(vy), float(wz))


def core_rtf(world: str, sim_seconds: float) -> tuple[float, int]:
    """Simulated seconds per wall second of the in-process core; also the contact count."""
    sim = config.make_simulator(world, seed=0)
    steps = int(sim_seconds / sim.dt_s)
    contacts = 0
    t0 = time.perf_counter()
    for chunk in range(0, steps, 160):
        sim.set_command(_drive_pattern(chunk))
        sim.run(160)
        contacts = sim.collision_count
    wall = time.perf_counter() - t0
    return sim_seconds / wall, contacts


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ros_rtf(world: str, wall_seconds: float) -> float:
    """Simulated seconds per wall second of explore_sim in lockstep behind a scan consumer that
    acknowledges every scan (what the SLAM node does), on a private roscore."""
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_HOSTNAME="127.0.0.1")
    env.pop("ROS_IP", None)
    launch = Path(tempfile.mkdtemp()) / "bench_sim.launch"
    launch.write_text(
        f"""<launch>
  <param name="/use_sim_time" value="true"/>
  <rosparam command="load" file="{config.CONFIG_DIR / "robot.yaml"}" ns="robot"/>
  <node pkg="explore" type="explore_sim" name="explore_sim" required="true">
    <rosparam command="load" file="{config.CONFIG_DIR / "sim.yaml"}"/>
    <param name="world" value="{config.resolve_world(world)}"/>
    <param name="real_time_factor" value="0.0"/>
    <rosparam param="lockstep_ack_topics">[/bench/scan_ack]</rosparam>
    <param name="min_scan_subscribers" value="1"/>
  </node>
</launch>
"""
    )
    # roslaunch starts its own master on the private port.
    proc = subprocess.Popen(
        ["roslaunch", "-p", str(port), str(launch)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        code = (
            "import rospy, time, sys\n"
            "from sensor_msgs.msg import LaserScan\n"
            "from std_msgs.msg import Header\n"
            "from geometry_msgs.msg import Twist\n"
            "rospy.init_node('bench_consumer')\n"
            "ack = rospy.Publisher('/bench/scan_ack', Header, queue_size=10)\n"
            "cmd = rospy.Publisher('/cmd_vel', Twist, queue_size=10)\n"
            "stamps = []\n"
            "def on_scan(m):\n"
            "    stamps.append((time.perf_counter(), m.header.stamp.to_sec()))\n"
            "    t = Twist(); t.linear.x = 0.3; t.angular.z = 0.5\n"
            "    cmd.publish(t)\n"
            "    ack.publish(Header(stamp=m.header.stamp))\n"
            "rospy.Subscriber('/scan', LaserScan, on_scan, queue_size=100)\n"
            "t_end = time.perf_counter() + 60\n"
            "while len(stamps) < 5 and time.perf_counter() < t_end: time.sleep(0.01)\n"
            "if len(stamps) < 5: sys.exit('explore_sim published no scans within 60 s')\n"
            f"time.sleep({wall_seconds})\n"
            "(w0, s0), (w1, s1) = stamps[4], stamps[-1]\n"
            "print((s1 - s0) / (w1 - w0))\n"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
        )
        if out.returncode != 0:
            raise RuntimeError(f"ROS consumer failed: {out.stderr.strip()[-500:]}")
        return float(out.stdout.strip().splitlines()[-1])
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()


def bench_sim(quick: bool) -> Result:
    """Real-time factor of the simulator in-process and through ROS (lockstep)."""
    world = "complex"
    rtf, contacts = core_rtf(world, 60.0 if quick else 300.0)
    print(
        f"sim: core_rtf {rtf:.0f}x real time on '{world}' (720 beams at 8 Hz, {contacts} contacts)"
    )
    rtf_ros = ros_rtf(world, 3.0 if quick else 10.0)
    print(f"sim: ros_rtf {rtf_ros:.1f}x real time through ROS in lockstep with a scan consumer")
    return {"core_rtf": rtf, "ros_rtf": rtf_ros, "world": world}


def random_obstacle_grid(n: int, fraction: float, seed: int) -> np.ndarray:
    """Boolean [n, n] obstacle grid with the corners free."""
    grid = np.random.default_rng(seed).random((n, n)) < fraction
    grid[0, 0] = grid[-1, -1] = False
    return grid


def maze_grid(n: int, seed: int) -> np.ndarray:
    """Boolean [n, n] obstacle grid of a perfect maze (1-cell corridors, depth-first carved)."""
    rng = np.random.default_rng(seed)
    m = (n - 1) // 2
    wall = np.ones((n, n), dtype=bool)
    seen = np.zeros((m, m), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    wall[1, 1] = False
    while stack:
        r, c = stack[-1]
        options = [
            (r + dr, c + dc)
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= r + dr < m and 0 <= c + dc < m and not seen[r + dr, c + dc]
        ]
        if not options:
            stack.pop()
            continue
        r2, c2 = options[rng.integers(len(options))]
        seen[r2, c2] = True
        wall[2 * r + 1 + (r2 - r), 2 * c + 1 + (c2 - c)] = False
        wall[2 * r2 + 1, 2 * c2 + 1] = False
        stack.append((r2, c2))
    return wall


def dijkstra_costs(obstacles: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Exact shortest 8-connected cost from start (row, col) to every cell (sqrt 2 diagonals, no
    corner cutting), by scipy's Dijkstra; inf where unreachable. Shape of obstacles."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    h, w = obstacles.shape
    free = ~obstacles
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, weights = [], [], []
    for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)):
        r0, r1, c0, c1 = max(0, -dr), h - max(0, dr), max(0, -dc), w - max(0, dc)
        ok = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc:  # both cells beside a diagonal step must be free
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        rows.append(idx[r0:r1, c0:c1][ok])
        cols.append(idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][ok])
        weights.append(np.full(int(ok.sum()), math.sqrt(2.0) if dr and dc else 1.0))
    graph = sp.csr_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w,) * 2
    )
    return dijkstra(graph, indices=idx[start]).reshape(h, w)


def must_expand(costs: np.ndarray, goal: tuple[int, int]) -> int:
    """Cells with g*(n) + octile(n, goal) < C*: every A* with the octile heuristic expands all of
    them before it can prove a path optimal (Dechter and Pearl 1985), whatever its queue."""
    rows, cols = np.indices(costs.shape)
    dr, dc = np.abs(rows - goal[0]), np.abs(cols - goal[1])
    octile = np.maximum(dr, dc) + (math.sqrt(2.0) - 1.0) * np.minimum(dr, dc)
    return int(np.count_nonzero(costs + octile < costs[goal] - 1e-9))


def bench_astar(quick: bool) -> Result:
    """Our A* against pyastar2d on the same grids, corner to corner."""
    import pyastar2d

    cases = [
        ("random_1000", random_obstacle_grid(1000, 0.2, seed=0), (0, 0), (999, 999)),
        ("maze_400", maze_grid(400, seed=0), (1, 1), (397, 397)),
    ]
    repeats = 2 if quick else 7
    res: Result = {}
    for name, obstacles, start, goal in cases:
        options = _core.CostmapOptions()
        options.inscribed_radius_m = 0.0  # the grids are the configuration space already
        options.inflation_radius_m = 0.0
        costmap = _core.Costmap(options)
        costmap.set_map(_core.GridMap(np.where(obstacles, 100, 0).astype(np.int8), 1.0))
        astar_options = _core.AStarOptions()
        astar_options.time_budget_s = 0.0
        planner = _core.AStarPlanner(astar_options)
        s_xy, g_xy = np.array([start[1], start[0]]), np.array([goal[1], goal[0]])
        ours = partial(planner.plan_cells, costmap, s_xy, g_xy)
        t_ours = _best_of(ours, repeats)
        weights = np.where(obstacles, np.inf, 1.0).astype(np.float32)
        theirs = partial(pyastar2d.astar_path, weights, start, goal, allow_diagonal=True)
        t_ref = _best_of(theirs, repeats)
        costs = dijkstra_costs(obstacles, start)
        reference = float(costs[goal])
        plan = ours()
        res[name] = {
            "ms": t_ours * 1e3,
            "pyastar2d_ms": t_ref * 1e3,
            "speedup": t_ref / t_ours,
            "cost": round(plan.cost, 4),
            "reference_cost": round(reference, 4),
            "expansions": plan.expansions,
            "must_expand": must_expand(costs, goal),
        }
        print(
            f"astar {name}: {t_ours * 1e3:.2f} ms, pyastar2d {t_ref * 1e3:.2f} ms: speedup"
            f" {t_ref / t_ours:.2f}x; cost {plan.cost:.4f} vs reference {reference:.4f}"
            f" ({plan.expansions} expansions; any A* with the octile heuristic expands at least"
            f" {res[name]['must_expand']})"
        )
    return res


def box_room_costmap() -> tuple[_core.Costmap, float]:
    """A 12 x 12 m room at 0.05 m with 25 random boxes (fixed seed), inflated as configured."""
    rng = np.random.default_rng(4)
    res_m, n = 0.05, 240
    cells = np.zeros((n, n), dtype=np.int8)
    cells[:2, :] = cells[-2:, :] = cells[:, :2] = cells[:, -2:] = 100
    for _ in range(25):
        x, y = rng.integers(20, n - 30, size=2)
        w, h = rng.integers(6, 16, size=2)
        cells[y : y + h, x : x + w] = 100
    costmap = _core.Costmap(_core.CostmapOptions())
    costmap.set_map(_core.GridMap(cells, res_m))
    return costmap, res_m


def bench_ompl(quick: bool) -> Result:
    """OMPL's InformedRRT* (0.2 s budget) against our A* + smoothing on the same costmap."""
    costmap, res_m = box_room_costmap()
    rng = np.random.default_rng(9)
    free = np.argwhere(costmap.costs == 0)
    astar = _core.AStarPlanner()
    rows = []
    for _ in range(5 if quick else 20):
        a, b = (free[rng.integers(len(free))][::-1] * res_m + res_m / 2 for _ in range(2))
        t0 = time.perf_counter()
        plan = astar.plan(costmap, a, b)
        path = np.array(_core.smooth_path(costmap, plan.cells)) if plan.ok() else None
        t_astar = time.perf_counter() - t0
        t0 = time.perf_counter()
        rrt = _core.plan_with_ompl(costmap, a, b)
        t_rrt = time.perf_counter() - t0
        if path is None or not rrt.ok():
            rows.append((plan.ok(), rrt.ok(), 0.0, 0.0, t_astar, t_rrt))
            continue
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        rows.append((True, True, length, rrt.length_m, t_astar, t_rrt))
    both = [r for r in rows if r[0] and r[1]]
    res = {
        "pairs": len(rows),
        "astar_solved": sum(r[0] for r in rows),
        "ompl_solved": sum(r[1] for r in rows),
        "astar_ms": float(np.median([r[4] for r in rows]) * 1e3),
        "ompl_ms": float(np.median([r[5] for r in rows]) * 1e3),
        "ompl_length_ratio": float(np.mean([r[3] / r[2] for r in both])) if both else None,
    }
    print(
        f"ompl: InformedRRT* {res['ompl_ms']:.0f} ms and {res['ompl_length_ratio']:.3f}x the"
        f" length of A* + smoothing ({res['astar_ms']:.1f} ms); solved"
        f" {res['ompl_solved']}/{res['pairs']} vs {res['astar_solved']}/{res['pairs']}"
    )
    return res


def bench_teb(quick: bool) -> Result:
    """TEB control cycles while driving to random goals in a 12 x 12 m room with 25 boxes."""
    rng = np.random.default_rng(4)
    costmap, res_m = box_room_costmap()
    astar = _core.AStarPlanner()
    teb = _core.TebPlanner(_core.TebOptions())
    free = np.argwhere(costmap.costs == 0)
    cycle_ms: list[float] = []
    reached = collisions = 0
    goals = 4 if quick else 20
    robot = _core.Pose2(*(free[rng.integers(len(free))][::-1] * res_m + res_m / 2), 0.0)
    for _ in range(goals):
        gy, gx = free[rng.integers(len(free))]
        goal = _core.Pose2(gx * res_m + res_m / 2, gy * res_m + res_m / 2, rng.uniform(-3, 3))
        plan = astar.plan(costmap, np.array([robot.x, robot.y]), np.array([goal.x, goal.y]))
        if not plan.ok():
            continue
        path = _core.smooth_path(costmap, plan.cells)
        teb.reset()
        velocity = _core.Twist2()
        for _ in range(600):  # 60 s at 10 Hz
            t0 = time.perf_counter()
            out = teb.plan(costmap, robot, velocity, path, goal)
            cycle_ms.append((time.perf_counter() - t0) * 1e3)
            if out.status == _core.TebStatus.GOAL_REACHED:
                reached += 1
                break
            if out.status == _core.TebStatus.COLLISION_AHEAD:
                collisions += 1
            c, s = math.cos(robot.yaw), math.sin(robot.yaw)
            dt = 0.1
            robot = _core.Pose2(
                robot.x + (c * out.cmd.vx - s * out.cmd.vy) * dt,
                robot.y + (s * out.cmd.vx + c * out.cmd.vy) * dt,
                robot.yaw + out.cmd.wz * dt,
            )
            velocity = out.cmd
    res = {
        "p50_ms": float(np.percentile(cycle_ms, 50)),
        "p99_ms": float(np.percentile(cycle_ms, 99)),
        "cycles": len(cycle_ms),
        "goals": goals,
        "goals_reached": reached,
        "collision_stops": collisions,
    }
    print(
        f"teb: {res['p50_ms']:.2f} ms p50, {res['p99_ms']:.2f} ms p99 per control cycle over"
        f" {len(cycle_ms)} cycles; {reached}/{goals} goals reached"
    )
    return res


def bench_slam(quick: bool) -> Result:
    """SLAM core throughput: scans per second on 720-beam simulator scans (the robot driving
    the complex world) and, when the anchors are there, on the Intel lab log."""
    from explore.tools import slam_eval

    sim = config.make_simulator("complex", seed=0)
    lidar = config.load_robot_model().lidar
    scans, odoms, stamps = [], [], []
    for k in range(240 if quick else 960):  # 30 or 120 s at 8 Hz
        sim.set_command(_drive_pattern(k * sim.steps_per_scan // 2))
        sim.step_to_next_scan()
        scans.append(sim.scan_ranges.copy())
        o = sim.odom_pose
        odoms.append(_core.Pose2(o.x, o.y, o.yaw))
        stamps.append(sim.scan_stamp_s)
    options = slam_eval.load_slam_options()
    options.sensor_pose = _core.Pose2(lidar.mount_x_m, lidar.mount_y_m, lidar.mount_yaw_rad)
    slam = _core.slam.Slam(options)
    t0 = time.perf_counter()
    for stamp, odom, ranges in zip(stamps, odoms, scans, strict=True):
        slam.add_scan(
            stamp,
            odom,
            ranges,
            lidar.angle_min(),
            lidar.angle_increment(),
            lidar.min_range_m,
            lidar.max_range_m,
        )
    wall = time.perf_counter() - t0
    res: Result = {
        "sim_scans_per_s": len(scans) / wall,
        "sim_realtime_factor": (stamps[-1] - stamps[0]) / wall,
        "sim_keyframes": len(slam.keyframe_poses()),
    }
    print(
        f"slam: {res['sim_scans_per_s']:.0f} scans/s on 720-beam simulator scans"
        f" ({res['sim_realtime_factor']:.0f}x real time, {res['sim_keyframes']} keyframes)"
    )
    intel = config.PACKAGE_DIR.parent / "shared" / "anchors" / "slam" / "intel.orig.bag"
    if intel.exists():
        log = slam_eval.read_bag(intel, max_scans=1500 if quick else 5000)
        out = slam_eval.run_slam(log, slam_eval.load_slam_options(), quiet=True)
        res["intel_scans"] = len(log.stamps_s)
        res["intel_scans_per_s"] = len(log.stamps_s) / out["wall_s"]
        res["intel_realtime_factor"] = log.data_s / out["wall_s"]
        print(
            f"slam: {res['intel_scans_per_s']:.0f} scans/s on the first {len(log.stamps_s)}"
            f" Intel scans ({res['intel_realtime_factor']:.0f}x real time)"
        )
    return res


def drive_random_valid(backend: Any, decisions: int, seed: int) -> tuple[float, float, int]:
    """Decisions of a uniform random policy over the valid targets on a backend, episodes
    restarted as they end. Returns (simulated seconds, wall seconds, decisions)."""
    from explore.decision import load_agent_config
    from explore.exploration import Episode
    from explore.policies import RandomValidPolicy

    ep = Episode(load_agent_config(), backend)
    policy = RandomValidPolicy(seed)
    wall0 = time.perf_counter()
    ep.start()
    clock0 = ep.obs.sim_time_s
    for _ in range(decisions):
        goal = policy.goal(ep)
        _, result, _ = ep.step(0) if goal is None else ep.step_to(goal)
        if result.terminated or result.truncated:
            ep.start()
    return ep.obs.sim_time_s - clock0, time.perf_counter() - wall0, decisions


def bench_env(quick: bool) -> Result:
    """The in-process backend (simulator + SLAM + navigator in C++) against the ROS graph on
    the same world and policy: simulated seconds per wall second and decisions per second."""
    from concurrent.futures import ThreadPoolExecutor

    from explore.env import CoreBackend
    from explore.nodes.decision import PARAMS, RosBackend
    from explore.rosgraph import launched

    world, n = "complex", (10 if quick else 40)
    sim_s, wall_s, _ = drive_random_valid(CoreBackend(world, seed=1), n, seed=1)
    core_rtf, core_dps = sim_s / wall_s, n / wall_s
    print(f"env: core {core_rtf:.1f}x real time, {core_dps:.2f} decisions/s ({n} on {world})")

    workers = os.cpu_count() or 2
    backends = [CoreBackend(world, seed=1 + i) for i in range(workers)]
    t0 = time.perf_counter()
    with ThreadPoolExecutor(workers) as pool:
        runs = list(pool.map(lambda b: drive_random_valid(b, n, seed=1), backends))
    wall = time.perf_counter() - t0
    par_rtf = sum(r[0] for r in runs) / wall
    print(f"env: {workers} core environments on threads: {par_rtf:.1f}x real time in all")

    import rospy

    launch = config.PACKAGE_DIR / "launch" / "sim_nav.launch"
    # The ROS graph is the noisier of the two (several processes on two cores): half as many
    # decisions as the core backend, not a quarter.
    n_ros = max(5, n // 2)
    with launched(launch, {"world": world, "map": "slam", "seed": 1}):
        rospy.init_node("bench_env", anonymous=True, disable_signals=True)
        params = {k: d for k, (d, _) in PARAMS.items()}
        params |= {"world": str(config.resolve_world(world)), "seed": 1}
        ros_sim, ros_wall, _ = drive_random_valid(RosBackend(params), n_ros, seed=1)
        rospy.signal_shutdown("done")
    ros_rtf, ros_dps = ros_sim / ros_wall, n_ros / ros_wall
    print(f"env: ROS graph {ros_rtf:.1f}x real time, {ros_dps:.2f} decisions/s ({n_ros})")
    res = {
        "core_rtf": core_rtf,
        "core_parallel_rtf": par_rtf,
        "ros_rtf": ros_rtf,
        "core_decisions_per_s": core_dps,
        "ros_decisions_per_s": ros_dps,
        "speedup": core_rtf / ros_rtf,
        "decisions_speedup": core_dps / ros_dps,
        "parallel_envs": workers,
        "world": world,
    }
    print(f"env: speedup {res['speedup']:.1f}x in sim time per wall second over the ROS graph")
    return res


def bench_train(quick: bool) -> Result:
    """train.launch on `simple` through the ROS graph: decisions per wall second and the real-time
    factor of the whole graph (simulator, SLAM, navigation and learner in lockstep)."""
    from explore.rosgraph import launched

    steps = 40 if quick else 150
    run_dir = Path(tempfile.mkdtemp(prefix="explore_bench_train_")) / "run"
    launch = config.PACKAGE_DIR / "launch" / "train.launch"
    args = {"world": "simple", "steps": steps, "run_dir": run_dir, "render_every": 0}
    log = run_dir.parent / "train.log"
    with launched(launch, args, log=log) as graph:
        deadline = time.monotonic() + 1800.0
        while graph.alive():
            if time.monotonic() > deadline:
                raise RuntimeError(f"train.launch did not finish {steps} decisions, see {log}")
            time.sleep(0.5)
    eps = [json.loads(x) for x in (run_dir / "episodes.jsonl").read_text().splitlines() if x]
    if len(eps) < 3 or eps[-1]["decisions"] < steps:
        raise RuntimeError(f"train.launch stopped after {len(eps)} episodes, see {log}")
    first, last = eps[0], eps[-1]  # from the end of the first episode: start-up excluded
    wall = last["unix_s"] - first["unix_s"]
    res = {
        "decisions_per_s": (last["decisions"] - first["decisions"]) / wall,
        "ros_rtf": (last["clock_s"] - first["clock_s"]) / wall,
        "decisions": last["decisions"] - first["decisions"],
        "episodes": len(eps) - 1,
        "wall_s": wall,
        "world": "simple",
    }
    print(
        f"train: {res['decisions_per_s']:.2f} decisions/s, ros_rtf {res['ros_rtf']:.1f}x over "
        f"{res['decisions']} decisions in {res['episodes']} episodes ({wall:.0f} s)"
    )
    return res


BENCHMARKS: dict[str, Callable[[bool], Result]] = {
    "lidar": bench_lidar,
    "sim": bench_sim,
    "astar": bench_astar,
    "teb": bench_teb,
    "ompl": bench_ompl,
    "per": bench_per,
    "slam": bench_slam,
    "train": bench_train,
    "env": bench_env,
}


def _finite(value: Any) -> Any:
    """JSON has no infinity: non-finite floats become null."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--only", default=",".join(BENCHMARKS), help=f"comma list of {', '.join(BENCHMARKS)}"
    )
    parser.add_argument("--json", type=Path, help="write the figures to this JSON file")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.only.split(",") if n.strip()]
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmark(s) {unknown}; known: {', '.join(BENCHMARKS)}")
    results = {name: BENCHMARKS[name](args.quick) for name in names}
    if args.json:
        args.json.write_text(json.dumps(_finite(results), indent=2, allow_nan=False) + "\n")
        print(f"wrote {args.json}")
    return 0
