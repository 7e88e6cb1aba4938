"""``hinav perf``: timings of the hot paths beside straightforward reference versions.

Each record is ``{name, median_ms, p99_ms, reference_median_ms, ratio}`` (``ratio`` =
reference median / median, measured in the same run), written to ``DIR/perf.json`` so
that every part of hinav adds its figures to the same file. Machines here are shared and
noisy: the figures are medians over many repetitions and the ratios are what to compare.

* ``dwa_cycle``: one DWA cycle (clearance grid from a 360-beam scan, 20 x 20 samples x 30
  steps, all critics) against :func:`reference_dwa_cycle`, the same algorithm written the
  way a first implementation would be: a Python loop over the samples and their time
  steps, scalar maths, one clearance look-up per point (through the numpy code: the
  compiled kernels are switched off for the references). The two must choose the same
  ``(v, omega)``; the record says whether they did.
* ``local_path``: one local-path generation to a sub-goal 2 m away (and its reference,
  the same generator driven by the reference cycle).
* ``dwa_cycle_pythonrobotics``: one cycle of the PythonRobotics DWA demo's configuration
  and cost, batch-first against a per-sample reference (see :mod:`hinav.bench.perf_dwa`).
* ``global_plan_1000``: A* on a 1000 x 1000 costmap (planning + smoothing).
* ``mpc_*``: the MPC backends (see :mod:`hinav.bench.perf_mpc`).
* ``mpc_tracker_step_np20`` and ``closed_loop_aisle``: the tracker's cycle beside its
  solve, and a whole episode's real-time factor in CPU time (see :mod:`hinav.bench.perf_loop`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path as FsPath

import numpy as np

from hinav._types import FloatArray
from hinav.bench.perf_common import PerfRecord, record, time_call
from hinav.core.lidar import Lidar, LidarConfig
from hinav.core.models import Footprint, Robot, RobotLimits, Unicycle
from hinav.core.world import CircleObstacle, World
from hinav.planning.backend import use_compiled
from hinav.planning.critics.curvature import path_curvature
from hinav.planning.dwa import DWAConfig, DWAPlanner
from hinav.planning.perception import ClearanceField, ObstacleView
from hinav.planning.window import admissible, dynamic_window, sample_window

# ---------------------------------------------------------------------------- DWA


def dwa_scene(seed: int = 0) -> tuple[DWAPlanner, FloatArray, FloatArray, FloatArray, ObstacleView]:
    """The benchmark scene: the paper's robot at the origin among 15 discs, a 360-beam scan.

    Returns:
        ``(planner, pose, velocity, target, view)``.
    """
    rng = np.random.default_rng(seed)
    robot = Robot(
        model=Unicycle(limits=RobotLimits(max_speed=0.3, max_yaw_rate=1.0, max_accel=0.5)),
        footprint=Footprint.circle(0.15),
    )
    centres: list[tuple[float, float]] = []
    while len(centres) < 15:
        c = rng.uniform([-1.0, -2.5], [4.5, 2.5])
        if np.hypot(*c) > 0.8 and all(np.hypot(*(c - np.array(o))) > 0.6 for o in centres):
            centres.append((float(c[0]), float(c[1])))
    world = World(bounds=(-6, -6, 6, 6), circles=tuple(CircleObstacle(c, 0.2) for c in centres))
    pose = np.array([0.0, 0.0, 0.0])
    scan = Lidar(LidarConfig(beams=360, range=5.0)).scan(world.snapshot(0.0), pose, rng)
    planner = DWAPlanner(
        DWAConfig(v_samples=20, w_samples=20, predict_time=3.0, rollout_step=0.1), robot, 0.1
    )
    return planner, pose, np.array([0.2, 0.0]), np.array([3.0, 0.5]), ObstacleView.from_scan(scan)


def vectorised_dwa_cycle(
    planner: DWAPlanner,
    pose: FloatArray,
    velocity: FloatArray,
    target: FloatArray,
    view: ObstacleView,
) -> FloatArray:
    """One cycle as hinav runs it: the clearance grid from the scan, then the DWA."""
    field = planner.field_for(view, pose[:2])
    return planner.evaluate(pose, velocity, target, field, velocity).command


def _arc_step(
    x: float, y: float, th: float, v: float, w: float, dt: float
) -> tuple[float, float, float]:
    half = 0.5 * w * dt
    sinc = 1.0 - half * half / 6.0 if abs(half) < 1e-4 else math.sin(half) / half
    chord = v * dt * sinc
    return x + chord * math.cos(th + half), y + chord * math.sin(th + half), th + w * dt


def reference_dwa_cycle(
    planner: DWAPlanner,
    pose: FloatArray,
    velocity: FloatArray,
    target: FloatArray,
    view: ObstacleView,
    field: ClearanceField | None = None,
    last: FloatArray | None = None,
    window_dt: float | None = None,
    v_samples: int | None = None,
    w_samples: int | None = None,
    margin: float | None = None,
) -> tuple[FloatArray, FloatArray | None]:
    """The same DWA cycle written sample by sample, step by step (the perf reference).

    Returns:
        ``(command (2,), chosen rollout (T + 1, 3) or None)``.
    """
    cfg = planner.config
    p = cfg.params
    lim = planner.robot.limits
    last = velocity if last is None else last
    field = planner.field_for(view, pose[:2]) if field is None else field
    dt_w = window_dt or cfg.window_dt or planner.period
    controls = sample_window(
        dynamic_window(velocity, lim, dt_w), v_samples or cfg.v_samples, w_samples or cfg.w_samples
    )
    steps, dt = planner.steps, cfg.rollout_step
    r = planner.circle_radius

    def clearance_at(x: float, y: float, below: float) -> float:
        return float(field.distance(np.array([[x, y]]), exact_below=below + r)[0]) - r

    keep = planner.margin if margin is None else margin
    now = float(field.distance(np.array([pose[:2]]), exact_below=None)[0]) - r
    threshold = keep if now >= keep else max(now - 1e-3, 0.0)
    reach_all = [abs(float(u[0])) * steps * dt for u in controls]
    arc_all = [max(rc, p.obstacle_range) for rc in reach_all]
    n = max(math.ceil(max(arc_all) / planner.arc_spacing), 1)
    rows: list[dict[str, float]] = []
    rollouts: list[list[tuple[float, float, float]]] = []
    for k in range(len(controls)):
        v, w = float(controls[k, 0]), float(controls[k, 1])
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        traj = [(x, y, th)]
        for _ in range(steps):
            x, y, th = _arc_step(x, y, th, v, w, dt)
            traj.append((x, y, th))
        rollouts.append(traj)
        speed = abs(v)
        curv = float(path_curvature(np.array([v]), np.array([w]), p.curvature_speed_floor)[0])
        length = arc_all[k]
        sign = -1.0 if v < 0 else 1.0
        ax, ay, ath = float(pose[0]), float(pose[1]), float(pose[2])
        clearance, t_hit, free_arc = math.inf, math.inf, length
        for j in range(1, n + 1):
            ax, ay, ath = _arc_step(ax, ay, ath, sign * length, sign * length * curv, 1.0 / n)
            c = clearance_at(ax, ay, threshold)
            s = length * j / n
            if s <= reach_all[k] + 1e-9:
                clearance = min(clearance, c)
                if c < threshold and math.isinf(t_hit) and speed > 0:
                    t_hit = s / speed
            if c < threshold and free_arc == length and j <= n:
                free_arc = s
        if speed < p.curvature_speed_floor:
            clearance, t_hit = math.inf, math.inf
            for j, (tx, ty, _) in enumerate(traj[1:]):
                c = clearance_at(tx, ty, threshold)
                clearance = min(clearance, c)
                if c < threshold and math.isinf(t_hit):
                    t_hit = (j + 1) * dt
        if math.isinf(clearance):
            clearance = clearance_at(
                *_arc_step(
                    float(pose[0]),
                    float(pose[1]),
                    float(pose[2]),
                    sign * length,
                    sign * length * curv,
                    1.0 / n,
                )[:2],
                threshold,
            )
        free = speed * t_hit if math.isfinite(t_hit) else math.inf
        valid = abs(w) <= float(planner.robot.model.yaw_rate_limit(np.array([v]))[0]) + 1e-9
        valid = valid and bool(admissible(np.array([[v, w]]), np.array([free]), lim)[0])
        if cfg.discard_colliding:
            valid = valid and math.isinf(t_hit)
        ex, ey, eth = traj[-1]
        rows.append(
            {
                "valid": float(valid),
                "heading": math.degrees(
                    math.pi
                    - abs(
                        math.remainder(
                            math.atan2(target[1] - ey, target[0] - ex) - eth, 2 * math.pi
                        )
                    )
                ),
                "velocity": max(v, 0.0),
                "obstacle": (
                    p.obstacle_max
                    if (free_arc if p.obstacle_mode == "arc" else clearance) >= p.obstacle_range
                    else max(free_arc if p.obstacle_mode == "arc" else clearance, 0.0)
                ),
                "goal_distance": 1.0
                / (math.hypot(ex - target[0], ey - target[1]) + p.goal_epsilon),
                "curvature": 1.0
                / (
                    abs(
                        curv
                        - float(
                            path_curvature(
                                np.array([last[0]]), np.array([last[1]]), p.curvature_speed_floor
                            )[0]
                        )
                    )
                    + planner.curvature_epsilon
                ),
            }
        )
    best, best_score = -1, -math.inf
    sums = {c.name: sum(row[c.name] for row in rows if row["valid"]) for c, _ in planner.critics}
    for k, row in enumerate(rows):
        if not row["valid"]:
            continue
        score = 0.0
        for critic, weight in planner.critics:
            total = sums[critic.name]
            score += weight * (row[critic.name] / total if total > 0 else 0.0)
        if score > best_score:
            best, best_score = k, score
    if best < 0:
        return planner.braking_command(velocity, dt_w), None
    return controls[best].copy(), np.array(rollouts[best])


def reference_local_path(
    planner: DWAPlanner,
    pose: FloatArray,
    velocity: FloatArray,
    goal: FloatArray,
    view: ObstacleView,
) -> int:
    """The local-path generator driven by :func:`reference_dwa_cycle` (iterations run)."""
    gen = planner.config.generator
    field = planner.field_for(
        view, 0.5 * (pose[:2] + goal), extra=0.5 * float(np.hypot(*(goal - pose[:2])))
    )
    apply = max(round(gen.step / planner.config.rollout_step), 1)
    state, vel = pose.copy(), velocity.copy()
    for it in range(1, int(gen.max_time / gen.step) + 1):
        cmd, traj = reference_dwa_cycle(
            planner,
            state,
            vel,
            goal,
            view,
            field,
            vel,
            gen.step,
            gen.v_samples,
            gen.w_samples,
            planner.margin + gen.extra_margin,
        )
        if traj is None:
            return it
        d = np.hypot(traj[1:, 0] - goal[0], traj[1:, 1] - goal[1])
        if np.any(d <= gen.tolerance):
            return it
        state, vel = traj[apply].copy(), cmd
    return it


def dwa_records(repeats: int = 200, seed: int = 0) -> list[PerfRecord]:
    """DWA cycle and local-path generation, vectorised and reference."""
    planner, pose, vel, target, view = dwa_scene(seed)
    fast = time_call(lambda: vectorised_dwa_cycle(planner, pose, vel, target, view), repeats)
    ref_repeats = max(3, repeats // 40)
    with use_compiled(False):  # the references stay first implementations: numpy look-ups
        ref = time_call(
            lambda: reference_dwa_cycle(planner, pose, vel, target, view), ref_repeats, 1
        )
        cmd_ref, _ = reference_dwa_cycle(planner, pose, vel, target, view)
    cmd_fast = vectorised_dwa_cycle(planner, pose, vel, target, view)
    same = bool(np.allclose(cmd_fast, cmd_ref, atol=1e-9))
    records = [
        record(
            "dwa_cycle_20x20x30",
            fast,
            ref,
            same_choice=same,
            command=cmd_fast.tolist(),
            reference_command=cmd_ref.tolist(),
        )
    ]
    goal = np.array([2.0, 0.0])
    gen_repeats = max(5, repeats // 10)
    gen = time_call(lambda: planner.generate_path(pose, vel, goal, view, vel), gen_repeats)
    with use_compiled(False):
        ref_gen = time_call(lambda: reference_local_path(planner, pose, vel, goal, view), 2, 0)
    status = planner.generate_path(pose, vel, goal, view, vel).status
    records.append(record("local_path_2m", gen, ref_gen, status=status))
    from hinav.bench.perf_dwa import demo_records

    records += demo_records(repeats)
    return records


def global_planner_records(repeats: int = 5, size: int = 1000) -> list[PerfRecord]:
    """A* with smoothing on a ``size`` x ``size`` costmap with random blocks."""
    from hinav.core.world import OccupancyGrid
    from hinav.planning.costmap import inflate
    from hinav.planning.global_planner import plan_path

    rng = np.random.default_rng(1)
    data = np.zeros((size, size), dtype=np.int16)
    for _ in range(size // 4):
        r, c = rng.integers(0, size - 20, size=2)
        data[r : r + rng.integers(5, 20), c : c + rng.integers(5, 20)] = 100
    data[:10, :10] = 0
    data[-10:, -10:] = 0
    grid = OccupancyGrid(data=data, resolution=0.05)
    costmap = inflate(grid, Footprint.circle(0.15))
    start = np.array([0.2, 0.2])
    goal = np.array([size * 0.05 - 0.2, size * 0.05 - 0.2])
    plan = time_call(lambda: plan_path(costmap, start, goal), repeats, 1)
    infl = time_call(lambda: inflate(grid, Footprint.circle(0.15)), repeats, 1)
    return [record(f"global_plan_{size}", plan), record(f"inflate_{size}", infl)]


def run_perf(repeats: int = 200, only: set[str] | None = None) -> list[PerfRecord]:
    """All perf records (``only``: a subset of ``dwa``, ``mpc``, ``global``, ``loop``)."""
    groups = only or {"dwa", "mpc", "global", "loop"}
    out: list[PerfRecord] = []
    if "dwa" in groups:
        out += dwa_records(repeats)
    if "global" in groups:
        out += global_planner_records()
    if "mpc" in groups:
        from hinav.bench.perf_mpc import mpc_perf_records

        out += mpc_perf_records(repeats)
    if "loop" in groups:
        from hinav.bench.perf_loop import loop_records

        out += loop_records(repeats)
    return out


def write_perf(records: list[PerfRecord], directory: str | FsPath) -> FsPath:
    """Merge ``records`` into ``DIR/perf.json`` (records of the same name are replaced)."""
    d = FsPath(directory)
    d.mkdir(parents=True, exist_ok=True)
    path = d / "perf.json"
    existing: list[PerfRecord] = []
    if path.exists():
        try:
            loaded = json.loads(path.read_text())
            existing = [r for r in loaded if isinstance(r, dict) and "name" in r]
        except (json.JSONDecodeError, TypeError):
            existing = []
    names = {r["name"] for r in records}
    merged = [r for r in existing if r["name"] not in names] + records
    path.write_text(json.dumps(merged, indent=2))
    return path
