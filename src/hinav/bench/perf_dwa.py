"""``hinav perf``: one DWA cycle in the configuration of a well-known reference demo.

The configuration is that of the Dynamic Window Approach demo of PythonRobotics
(``PathPlanning/DynamicWindowApproach/dynamic_window_approach.py``, A. Sakai et al.):
a circular robot of radius 1 m, ``v`` in [-0.5, 1] m/s, ``|omega| <= 40 deg/s``, window
accelerations 0.2 m/s^2 and 40 deg/s^2 over ``dt = 0.1 s``, samples every 0.01 m/s and
0.1 deg/s, 3 s predictions, fifteen point obstacles, start ``(0, 0, pi/8)`` at rest, goal
``(10, 10)``. Its algorithm, as that demo states it:

* window: :func:`~hinav.planning.window.dynamic_window` (the same ``V_s ∩ V_d``);
  samples ``lo + i * resolution`` inside ``[lo, hi)`` on both axes (``numpy.arange``);
* rollout: Euler steps of ``dt`` that turn first, ``yaw += omega dt`` then
  ``x += v cos(yaw) dt``, ``y += v sin(yaw) dt``, while the accumulated time ``<= 3 s``;
* cost (minimised): ``0.15 |angle(goal - end) - end yaw|`` (wrapped) ``+ 1.0 (v_max -
  v) + 1.0 / min distance`` from any pose of the rollout (the start included) to any
  obstacle, ``inf`` when that distance is ``<= 1 m``; among equal costs the last sample
  wins; a chosen ``|v| < 0.001`` from rest turns at ``-40 deg/s`` (so it does not stall).

hinav's own :meth:`~hinav.planning.dwa.DWAPlanner.evaluate` cannot express that cost (its
critics are maximised after normalising each over the admissible samples, eq. 5, its
rollouts are exact arcs and its samples include the window's ends), so the record's
``median_ms`` times :func:`demo_cycle`, that algorithm written batch-first here, against
:func:`reference_demo_cycle`, the same one written sample by sample and step by step
with scalar maths; the two must choose the same ``(v, omega)``. hinav's ``evaluate`` with
its closest critics (heading, velocity and clearance-mode obstacle, the demo's weights)
is timed on the same scene beside them (``hinav_*`` keys), for scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.models import Footprint, Robot, RobotLimits, Unicycle
from hinav.planning.dwa import DWAConfig, DWAPlanner
from hinav.planning.perception import ObstacleView
from hinav.planning.window import dynamic_window

PerfRecord = dict[str, Any]


@dataclass(frozen=True, kw_only=True)
class DemoConfig:
    """The demo's parameters (SI units, radians)."""

    max_speed: float = 1.0  # [m/s]
    min_speed: float = -0.5  # [m/s]
    max_yaw_rate: float = math.radians(40.0)  # [rad/s]
    max_accel: float = 0.2  # [m/s^2]
    max_yaw_accel: float = math.radians(40.0)  # [rad/s^2]
    v_resolution: float = 0.01  # [m/s]
    yaw_rate_resolution: float = math.radians(0.1)  # [rad/s]
    dt: float = 0.1  # [s] window period and rollout step
    predict_time: float = 3.0  # [s]
    goal_gain: float = 0.15  # [1/rad]
    speed_gain: float = 1.0  # [s/m]
    obstacle_gain: float = 1.0  # [m]
    stuck_speed: float = 0.001  # [m/s]
    robot_radius: float = 1.0  # [m]

    @cached_property
    def limits(self) -> RobotLimits:
        return RobotLimits(
            max_speed=self.max_speed,
            min_speed=self.min_speed,
            max_yaw_rate=self.max_yaw_rate,
            max_accel=self.max_accel,
            max_yaw_accel=self.max_yaw_accel,
        )

    @cached_property
    def steps(self) -> int:
        """Rollout steps: one per ``dt`` while the accumulated time is ``<= predict_time``."""
        t, steps = 0.0, 0
        while t <= self.predict_time:
            steps += 1
            t += self.dt
        return steps


DEMO_OBSTACLES = np.array(
    [
        [-1.0, -1.0],
        [0.0, 2.0],
        [4.0, 2.0],
        [5.0, 4.0],
        [5.0, 5.0],
        [5.0, 6.0],
        [5.0, 9.0],
        [8.0, 9.0],
        [7.0, 9.0],
        [8.0, 10.0],
        [9.0, 11.0],
        [12.0, 13.0],
        [12.0, 12.0],
        [15.0, 15.0],
        [13.0, 13.0],
    ]
)
"""``(15, 2)`` the demo's point obstacles [m]."""

DEMO_POSE = np.array([0.0, 0.0, math.pi / 8.0])
DEMO_VELOCITY = np.array([0.0, 0.0])
DEMO_GOAL = np.array([10.0, 10.0])


def demo_samples(velocity: FloatArray, cfg: DemoConfig) -> tuple[FloatArray, FloatArray]:
    """The window's samples: ``(v (Nv,) [m/s], omega (Nw,) [rad/s])``, half-open grids."""
    win = dynamic_window(velocity, cfg.limits, cfg.dt)
    v = np.arange(win.v_lo, win.v_hi, cfg.v_resolution)
    w = np.arange(win.w_lo, win.w_hi, cfg.yaw_rate_resolution)
    return v, w


def _choose(cost: FloatArray, controls: FloatArray, velocity: FloatArray, cfg: DemoConfig) -> Any:
    """The last sample of least cost, with the demo's turn-when-stuck rule."""
    last = len(cost) - 1 - int(np.argmin(cost[::-1]))
    v, w = float(controls[last, 0]), float(controls[last, 1])
    if abs(v) < cfg.stuck_speed and abs(float(velocity[0])) < cfg.stuck_speed:
        w = -cfg.max_yaw_accel
    return np.array([v, w]), last


def demo_rollouts(pose: FloatArray, v: FloatArray, w: FloatArray, cfg: DemoConfig) -> FloatArray:
    """The demo's Euler rollouts of the ``v x omega`` sample grid: ``(K, T + 1, 3)`` poses
    with ``K = Nv Nw`` in :func:`demo_controls` order."""
    out = _rollouts_time_major(pose, v, w, cfg)
    return np.ascontiguousarray(out.reshape(cfg.steps + 1, -1, 3).transpose(1, 0, 2))


def demo_controls(v: FloatArray, w: FloatArray) -> FloatArray:
    """The sample grid as ``(Nv Nw, 2)`` ``(v, omega)`` pairs, ``v`` major."""
    grid = np.empty((len(v), len(w), 2))
    grid[..., 0] = v[:, None]
    grid[..., 1] = w[None, :]
    return grid.reshape(-1, 2)


def _rollouts_time_major(
    pose: FloatArray, v: FloatArray, w: FloatArray, cfg: DemoConfig
) -> FloatArray:
    """:func:`demo_rollouts` as ``(T + 1, Nv, Nw, 3)``.

    The heading depends on ``omega`` only, so its running sum and its cosine and sine are
    computed once per ``omega`` (``(T + 1, Nw)``) and shared by every ``v``. The running
    sums go down the time axis (``numpy.cumsum``, sequential), so every pose is the float
    the step-by-step loop computes.
    """
    steps, dt = cfg.steps, cfg.dt
    inc_yaw = np.empty((steps + 1, len(w)))
    inc_yaw[0] = pose[2]
    inc_yaw[1:] = w * dt
    yaw = np.cumsum(inc_yaw, axis=0)
    out = np.empty((steps + 1, len(v), len(w), 3))
    out[..., 2] = yaw[:, None, :]
    inc = np.empty((steps + 1, len(v), len(w)))
    for axis, trig in ((0, np.cos), (1, np.sin)):
        inc[0] = pose[axis]
        np.multiply(v[None, :, None] * trig(yaw[1:])[:, None, :], dt, out=inc[1:])
        out[..., axis] = np.cumsum(inc, axis=0)
    return out


def _candidate_obstacles(
    pose: FloatArray, controls: FloatArray, obstacles: FloatArray, cfg: DemoConfig
) -> FloatArray:
    """The obstacles ``(M, 2)`` [m] that can be nearest to some pose of some rollout.

    Every pose lies within ``L = max |v| T dt`` of the start (each step moves ``|v| dt``),
    so the nearest obstacle of any pose is within ``d0 + L`` of it (``d0``: the start's
    nearest distance) and within ``d0 + 2 L`` of the start. The others cannot give the
    minimum, and dropping them leaves every minimum the same float.
    """
    d = np.hypot(obstacles[:, 0] - pose[0], obstacles[:, 1] - pose[1])
    reach = float(np.max(np.abs(controls[:, 0]))) * cfg.steps * cfg.dt
    keep = d <= float(np.min(d)) + 2.0 * reach * (1.0 + 1e-9) + 1e-9
    return np.asarray(obstacles[keep])


def demo_cycle(
    pose: FloatArray,
    velocity: FloatArray,
    goal: FloatArray,
    obstacles: FloatArray,
    cfg: DemoConfig,
) -> tuple[FloatArray, FloatArray]:
    """One cycle of the demo's algorithm, batch-first.

    Returns:
        ``(command (2,) [m/s, rad/s], costs (K,) [-])``.
    """
    v, w = demo_samples(velocity, cfg)
    controls = demo_controls(v, w)
    traj = _rollouts_time_major(pose, v, w, cfg).reshape(cfg.steps + 1, -1, 3)
    end = traj[-1]
    err = np.arctan2(goal[1] - end[:, 1], goal[0] - end[:, 0]) - end[:, 2]
    to_goal = np.abs(np.arctan2(np.sin(err), np.cos(err)))
    speed = cfg.max_speed - controls[:, 0]
    near = _candidate_obstacles(pose, controls, obstacles, cfg)
    nearest = np.full(len(controls), np.inf)
    for ox, oy in near:  # a few obstacles (see _candidate_obstacles), each over (T + 1, K)
        r = np.hypot(traj[..., 0] - ox, traj[..., 1] - oy)
        np.minimum(nearest, r.min(axis=0), out=nearest)
    with np.errstate(divide="ignore"):
        ob = np.where(nearest <= cfg.robot_radius, np.inf, 1.0 / nearest)
    cost = cfg.goal_gain * to_goal + cfg.speed_gain * speed + cfg.obstacle_gain * ob
    return _choose(cost, controls, velocity, cfg)[0], cost


def reference_demo_cycle(
    pose: FloatArray,
    velocity: FloatArray,
    goal: FloatArray,
    obstacles: FloatArray,
    cfg: DemoConfig,
) -> FloatArray:
    """The same cycle sample by sample, step by step, scalar maths (the perf reference).

    Returns:
        ``(2,)`` the chosen ``(v [m/s], omega [rad/s])``.
    """
    v_grid, w_grid = demo_samples(velocity, cfg)
    obs = [(float(o[0]), float(o[1])) for o in obstacles]
    gx, gy = float(goal[0]), float(goal[1])
    best_cost, best = math.inf, (0.0, 0.0)
    for v in v_grid.tolist():
        for w in w_grid.tolist():
            x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
            nearest = min(math.hypot(x - ox, y - oy) for ox, oy in obs)
            for _ in range(cfg.steps):
                yaw += w * cfg.dt
                x += v * math.cos(yaw) * cfg.dt
                y += v * math.sin(yaw) * cfg.dt
                for ox, oy in obs:
                    nearest = min(nearest, math.hypot(x - ox, y - oy))
            err = math.atan2(gy - y, gx - x) - yaw
            to_goal = abs(math.atan2(math.sin(err), math.cos(err)))
            ob = math.inf if nearest <= cfg.robot_radius else 1.0 / nearest
            cost = (
                cfg.goal_gain * to_goal
                + cfg.speed_gain * (cfg.max_speed - v)
                + cfg.obstacle_gain * ob
            )
            if cost <= best_cost:
                best_cost, best = cost, (v, w)
    v, w = best
    if abs(v) < cfg.stuck_speed and abs(float(velocity[0])) < cfg.stuck_speed:
        w = -cfg.max_yaw_accel
    return np.array([v, w])


def demo_planner(cfg: DemoConfig, v_samples: int, w_samples: int) -> DWAPlanner:
    """hinav's DWA on the demo's robot with its closest critics and the demo's weights."""
    robot = Robot(
        model=Unicycle(limits=cfg.limits),
        footprint=Footprint.circle(cfg.robot_radius),
        safety_margin=0.0,
    )
    config = DWAConfig(
        critics={"heading": cfg.goal_gain, "velocity": cfg.speed_gain, "obstacle": 1.0},
        v_samples=v_samples,
        w_samples=w_samples,
        predict_time=cfg.predict_time,
        rollout_step=cfg.dt,
        window_dt=cfg.dt,
        margin=0.0,
        params={"obstacle": {"mode": "clearance", "range": 3.0, "max": 3.0}},
    )
    return DWAPlanner(config, robot, cfg.dt)


def demo_records(repeats: int = 200) -> list[PerfRecord]:
    """``dwa_cycle_pythonrobotics``: the demo's first cycle, batch-first vs per sample."""
    from hinav.bench.perf_common import record, time_call

    cfg = DemoConfig()
    pose, vel, goal, obs = DEMO_POSE, DEMO_VELOCITY, DEMO_GOAL, DEMO_OBSTACLES
    v, w = demo_samples(vel, cfg)
    fast = time_call(lambda: demo_cycle(pose, vel, goal, obs, cfg), repeats)
    ref_repeats = max(3, repeats // 40)
    ref = time_call(lambda: reference_demo_cycle(pose, vel, goal, obs, cfg), ref_repeats, 1)
    cmd_fast = demo_cycle(pose, vel, goal, obs, cfg)[0]
    cmd_ref = reference_demo_cycle(pose, vel, goal, obs, cfg)
    planner = demo_planner(cfg, len(v), len(w))
    view = ObstacleView(points=obs.copy())

    def hinav_cycle() -> FloatArray:
        field = planner.field_for(view, pose[:2])
        return planner.evaluate(pose, vel, goal, field, vel).command

    hinav = time_call(hinav_cycle, repeats)
    cmd_hinav = hinav_cycle()
    return [
        record(
            "dwa_cycle_pythonrobotics",
            fast,
            ref,
            same_choice=bool(np.array_equal(cmd_fast, cmd_ref)),
            command=cmd_fast.tolist(),
            reference_command=cmd_ref.tolist(),
            samples=[len(v), len(w), cfg.steps],
            hinav_median_ms=float(np.median(hinav)),
            hinav_command=cmd_hinav.tolist(),
            hinav_cost_expressible=False,
        )
    ]


__all__ = [
    "DEMO_GOAL",
    "DEMO_OBSTACLES",
    "DEMO_POSE",
    "DEMO_VELOCITY",
    "DemoConfig",
    "demo_controls",
    "demo_cycle",
    "demo_planner",
    "demo_records",
    "demo_rollouts",
    "reference_demo_cycle",
]
