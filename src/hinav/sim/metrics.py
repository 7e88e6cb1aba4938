"""Episode metrics (a public contract: ``metrics.json`` keys are never renamed or dropped).

Tracking errors follow SPEC section 6: the error is the robot's position minus the
nearest point of the path the controller tracks at that moment (the local path in
avoidance mode, the global path otherwise), split into x and y; IAE integrates its
absolute value over time. ``*_global`` measures the same against the global path.
Smoothness and safety follow MRPB 1.0's definitions (``doc/main.pdf`` of that benchmark).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hinav.nav.deadlines import STAGES
from hinav.sim.log import EpisodeLog

METRIC_KEYS = (
    "status", "success", "time_s", "path_length_m", "iae_x", "iae_y", "iae_x_global",
    "iae_y_global", "mean_error_x", "mean_error_y", "mean_error_x_global",
    "mean_error_y_global", "max_lateral_error_global", "min_clearance_m",
    "time_near_obstacles_pct", "control_ms_mean", "control_ms_p95", "control_ms_p99",
    "control_ms_max", "control_ms_overruns", "deadline_overruns", "path_smoothness",
    "velocity_smoothness", "avoidance_time_s", "mode_switches",
    "cycles", "safety_slowdowns", "safety_stops", "safety_evasions", "safety_time_s",
    "safety_turns", "standstill_s", "standstills", "yield_s", "yields",
)  # fmt: skip

REST_SPEED = 0.01
"""[m/s and rad/s] Below both, the robot is at rest (``standstill_s``)."""

MIN_STANDSTILL = 0.5
"""[s] Shortest rest that counts as a standstill (not a reversal through zero)."""

SAFETY_ACTIONS = ("none", "slow", "stop", "evade", "turn")
"""Values of the log's ``safety`` column (:class:`~hinav.nav.safety.SafetyAction`)."""


def wall_clock(key: str) -> bool:
    """Whether metric ``key`` is a wall-clock measurement (not deterministic: kept out of
    the golden logs and of a results store's metrics, which go to its timings)."""
    return "_ms" in key or key.startswith("deadline_overruns")


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def episode_metrics(
    log: EpisodeLog,
    *,
    status: str,
    time_s: float,
    path_length_m: float,
    safety_distance: float = 0.1,
    control_period: float | None = None,
    goal: tuple[float, float] | None = None,
    goal_tolerance: float = 0.2,
) -> dict[str, Any]:
    """Compute the metrics of one episode from its log.

    Args:
        log: The per-cycle log.
        status: Final status (``succeeded``, ``collided``, ``timeout``, ``stuck``, ...).
        time_s: Episode duration [s].
        path_length_m: Distance driven [m] (integrated at the physics rate).
        safety_distance: MRPB's ``d_safe`` [m] for ``time_near_obstacles_pct``.
        control_period: The control period T [s]; ``control_ms_overruns`` counts the cycles
            whose wall-clock time exceeded it (``None`` without a period).
            ``deadline_overruns`` counts the cycles in which the cycle or a stage ran over
            its :class:`~hinav.nav.deadlines.CycleBudget` (``deadline_overruns_<stage>``
            per stage), from the log's timing columns.
        goal: ``(2,)`` the goal [m]: rest within ``goal_tolerance + 0.1`` of it is not a
            standstill (:func:`standstill_metrics`).
        goal_tolerance: The goal tolerance [m].

    Returns:
        A JSON-ready dict with at least the keys of :data:`METRIC_KEYS`; values that do
        not exist for the episode (no cycles) are ``None``. ``safety_*`` count the safety
        layer's interventions (:func:`safety_metrics`).
    """
    n = len(log)
    out: dict[str, Any] = {
        "status": status,
        "success": status == "succeeded",
        "time_s": float(time_s),
        "path_length_m": float(path_length_m),
        "cycles": n,
    }
    if n == 0:
        for key in METRIC_KEYS:
            out.setdefault(key, None)
        return out
    t = log["t"]
    dt = np.diff(np.append(t, max(time_s, t[-1])))
    for suffix, ex, ey in (("", "err_x", "err_y"), ("_global", "gerr_x", "gerr_y")):
        ax, ay = np.abs(log[ex]), np.abs(log[ey])
        out[f"iae_x{suffix}"] = float(np.sum(ax * dt))
        out[f"iae_y{suffix}"] = float(np.sum(ay * dt))
        out[f"mean_error_x{suffix}"] = float(np.mean(ax))
        out[f"mean_error_y{suffix}"] = float(np.mean(ay))
    out["max_lateral_error_global"] = float(np.max(np.hypot(log["gerr_x"], log["gerr_y"])))
    clear = log["clearance"]
    out["min_clearance_m"] = _finite(float(np.min(clear)))
    near = clear <= safety_distance
    out["time_near_obstacles_pct"] = float(100.0 * np.sum(dt[near]) / max(np.sum(dt), 1e-12))

    ms = log.timing.get("control_ms")
    if ms is not None and len(ms):
        out["control_ms_mean"] = float(np.mean(ms))
        out["control_ms_p95"] = float(np.percentile(ms, 95))
        out["control_ms_p99"] = float(np.percentile(ms, 99))
        out["control_ms_max"] = float(np.max(ms))
        out["control_ms_overruns"] = (
            int(np.sum(ms > 1e3 * control_period)) if control_period is not None else None
        )
    else:
        out["control_ms_mean"] = out["control_ms_p95"] = out["control_ms_max"] = None
        out["control_ms_p99"] = out["control_ms_overruns"] = None
    over = log.timing.get("deadline_overrun")
    out["deadline_overruns"] = int(np.sum(over > 0)) if over is not None and len(over) else None
    for stage in STAGES:
        col = log.timing.get(f"{stage}_overrun")
        key = f"deadline_overruns_{stage}"
        out[key] = int(np.sum(col > 0)) if col is not None and len(col) else None

    pos = np.column_stack([log["x"], log["y"]])
    if len(pos) >= 3:
        dx = np.diff(pos, axis=0)
        out["path_smoothness"] = float(np.sum(np.sum(np.diff(dx, axis=0) ** 2, axis=1)))
    else:
        out["path_smoothness"] = 0.0
    if n >= 2:
        out["velocity_smoothness"] = float(np.mean(np.abs(np.diff(log["v"])) / np.diff(t)))
    else:
        out["velocity_smoothness"] = 0.0
    mode = log["mode"]
    out["avoidance_time_s"] = float(np.sum(dt[mode > 0.5]))
    out["mode_switches"] = int(np.count_nonzero(np.diff(mode) != 0))
    out.update(safety_metrics(log, dt))
    yielding = yielding_cycles(log)  # decoded once for both
    out.update(standstill_metrics(log, dt, goal, goal_tolerance, yielding=yielding))
    out.update(yield_metrics(log, dt, yielding=yielding))
    return out


def yielding_cycles(log: EpisodeLog) -> np.ndarray | None:
    """Whether the planner yielded to a crossing mover in each cycle (``planner_state``
    ``yield``), ``(N,)``; ``None`` for a log without the column."""
    if "planner_state" not in log.columns or "planner_state" not in log.legends:
        return None
    return np.asarray(np.array(log.decoded("planner_state")) == "yield")


def yield_metrics(
    log: EpisodeLog, dt: np.ndarray, *, yielding: np.ndarray | None = None
) -> dict[str, Any]:
    """Time the planner yielded to a crossing mover (``planner_state`` ``yield``):
    ``yield_s`` [s], and ``yields``, how many times it started to. ``yielding``: the
    log's :func:`yielding_cycles`, if the caller has them."""
    on = yielding if yielding is not None else yielding_cycles(log)
    if on is None:
        return {"yield_s": 0.0, "yields": 0}
    starts = int(np.count_nonzero(on[1:] & ~on[:-1]) + (1 if len(on) and on[0] else 0))
    return {"yield_s": float(np.sum(dt[on])), "yields": starts}


def standstill_metrics(
    log: EpisodeLog,
    dt: np.ndarray,
    goal: tuple[float, float] | None = None,
    goal_tolerance: float = 0.2,
    *,
    yielding: np.ndarray | None = None,
) -> dict[str, Any]:
    """Time at rest that nothing explains: ``standstill_s`` [s] and ``standstills`` (how
    many). The robot is at rest when its speed and yaw rate are both below
    :data:`REST_SPEED`; a cycle at rest is excused when the safety layer intervened (a
    safety stop), a fault was detected, the robot is at the goal (within
    ``goal_tolerance + 0.1`` [m] of ``goal``) or the planner yields to a mover
    (``planner_state`` ``yield``). A standstill is a run of unexcused cycles at rest that
    lasts at least :data:`MIN_STANDSTILL`: waiting for a replan, a tracker settled at zero
    speed, a retry loop in front of an obstacle.

    Args:
        log: The per-cycle log.
        dt: ``(N,)`` duration of each cycle [s].
        goal: ``(2,)`` the goal [m], or ``None``.
        goal_tolerance: The goal tolerance [m].
        yielding: The log's :func:`yielding_cycles`, if the caller has them.
    """
    rest = (np.abs(log["v"]) < REST_SPEED) & (np.abs(log["omega"]) < REST_SPEED)
    excused = np.zeros(len(rest), dtype=bool)
    if "safety" in log.columns and "safety" in log.legends:
        excused |= np.array(log.decoded("safety")) != "none"
    if "fault" in log.columns and "fault" in log.legends:
        excused |= np.isin(np.array(log.decoded("fault")), ["", "none"], invert=True)
    on = yielding if yielding is not None else yielding_cycles(log)
    if on is not None:
        excused |= on
    if goal is not None:
        near = np.hypot(log["x"] - goal[0], log["y"] - goal[1]) <= goal_tolerance + 0.1
        excused |= near
    still = rest & ~excused
    total, count, run = 0.0, 0, 0.0
    for i in range(len(still) + 1):
        if i < len(still) and still[i]:
            run += float(dt[i])
            continue
        if run >= MIN_STANDSTILL - 1e-9:
            total += run
            count += 1
        run = 0.0
    return {"standstill_s": total, "standstills": count}


def _runs(mask: np.ndarray) -> int:
    """Number of runs of consecutive ``True`` in a boolean array."""
    m = np.asarray(mask, dtype=bool)
    return int(np.count_nonzero(m[1:] & ~m[:-1]) + (1 if len(m) and m[0] else 0))


def safety_metrics(log: EpisodeLog, dt: np.ndarray) -> dict[str, Any]:
    """The safety layer's interventions (:mod:`hinav.nav.safety`), from the log's ``safety``
    column: ``safety_slowdowns``, ``safety_stops`` and ``safety_evasions`` count the
    interventions (runs of consecutive cycles that slowed, stopped or replaced the command
    to evade a moving obstacle), ``safety_turns`` the turns in place it sent instead of a
    command that would have got closer, ``safety_time_s`` the time [s] with any of them. All 0
    without a safety layer.

    Args:
        log: The per-cycle log.
        dt: ``(N,)`` duration of each cycle [s].
    """
    if "safety" not in log.columns or "safety" not in log.legends:
        return {
            "safety_slowdowns": 0,
            "safety_stops": 0,
            "safety_evasions": 0,
            "safety_turns": 0,
            "safety_time_s": 0.0,
        }
    actions = np.array(log.decoded("safety"))
    slow, stop, evade = actions == "slow", actions == "stop", actions == "evade"
    turn = actions == "turn"
    return {
        "safety_slowdowns": _runs(slow),
        "safety_stops": _runs(stop),
        "safety_evasions": _runs(evade),
        "safety_turns": _runs(turn),
        "safety_time_s": float(np.sum(dt[slow | stop | evade | turn])),
    }
