"""The safety layer: the last check before the motors, and the stack's fault monitor.

Beyond the paper (its stack has no such layer), in the manner of nav2's collision monitor.
:class:`SafetyLayer` runs after the tracker every control cycle (:class:`~hinav.nav.
navigator.Navigator` calls :meth:`SafetyLayer.guard`) and does two things.

**Command check.** The tracker's command ``(v, omega)`` is simulated forward over its
stopping distance: the drive follows the command for the reaction time (by default two
control periods: the next cycle's command, which could be a stop, takes effect one period
later, and one more period covers actuation latency), then brakes to rest at the
deceleration limit, with the simulator's drive model (velocity ramps within the
acceleration limits, :func:`drive_response`), from the measured velocity. The rollout
lasts at least ``horizon`` seconds (the robot at rest after it stops) so that moving
obstacles that keep coming are seen. Every pose of the rollout is checked exactly
(:func:`~hinav.core.collision.points_clearance`, the robot's real footprint) against

* the latest scan's points in the world frame (isolated points with no neighbour within
  ``neighbor_radius`` are ignored: a lone phantom return is not an obstacle, while any
  real obstacle within stopping range is hit by several beams), and
* the known moving obstacles: the planning layer's moving-cluster tracks (the tracker
  behind its :meth:`~hinav.planning.tracking.MovingObstacleTracker.predicted_points`),
  or the safety layer's own :class:`~hinav.planning.tracking.MovingObstacleTracker` when
  the planner tracks none. Each track's points are moved along its velocity to the time
  of each rollout pose (the current points stay in the scan too, so a person who stops
  is still avoided).

Between two rollout samples a footprint point moves at most ``gap = (|v|max + |omega|max
r_c) step``, so a rollout is accepted when its clearance stays at or above
``stop_margin + gap / 2``. Candidates are the command scaled by ``1, ..., 1/(n-1), 0``
(the curvature is kept), and before the zero the command's yaw rate alone (a turn in
place); the first acceptable one is sent: ``none`` (unchanged), ``slow`` (scaled), ``turn``
or ``stop`` (zero, so the drive brakes at its limit). When the robot is
already within the margin, a candidate is acceptable if it does not get closer. When no
candidate is acceptable (a moving obstacle that will reach the robot whatever it does),
the one whose violation comes latest, then the one that keeps the most clearance, then
the slowest, is sent (reason ``unavoidable``). While the scan is stale (no new scan for
1.5 periods) or mostly invalid, the speed is capped at ``stale_scale``; within
``near_moving`` of a moving obstacle it is capped at ``near_moving_speed`` (speed and
separation monitoring, as ISO/TS 15066 asks of robots near people: a person who turns
towards a robot close by is met at a crawl, not at full speed).

**Evasion.** Standing still is no defence against a person who walks at the robot, and
one faster than the robot cannot be outrun. Whenever the command slows the robot down or
is a crawl (or the layer evaded last cycle), :meth:`SafetyLayer._evade` follows the
moving obstacles ``evade_horizon`` seconds ahead; when both a stop and the command (then a
stop) would be met, it sends the best of a set of escapes (turn to one of
``evade_headings`` headings at half or full speed, then brake), ranked by when they are
first met as predicted, then with the spread below. The escapes are predicted with the
share of the odometry the robot was seen to move (slip), keep within ``evade_corridor``
of the global path, count a mover's clearance ``evade_spread`` m/s smaller per second
ahead (its velocity is an estimate), and last cycle's escape is kept unless another is
``evade_stick`` seconds better.

**Fault monitor.** The inputs are checked before the command (a fault sticks: from then
on every command is a stop, and the episode ends with the fault's status once the robot
is at rest):

* ``sensor_fault``: no valid scan for ``scan_timeout`` seconds (no new scan, or more than
  ``max_invalid_beams`` of its beams ``nan``), or odometry that is not finite;
* ``localization_fault``: a pose estimate that is not finite, or that jumps farther than
  the robot can move (``max_speed dt + max_pose_jump``; yaw alike);
* ``actuation_fault``: the measured velocity departs from the drive model's response to
  the commands sent (open loop: by more than ``actuation_tolerance`` or
  ``actuation_relative`` of the command) for ``actuation_timeout`` seconds (saturation,
  a stalled motor), or the pose moved less than ``slip_ratio`` of the distance the
  odometry reports (less 5 cm for the estimate's noise) over two seconds (slip);
* ``controller_fault``: the tracker's solver has failed (``solver_status`` not
  ``success``) for ``controller_timeout`` seconds in a row (its fallbacks cover shorter
  outages).

Everything here is pure computation on the observation; the layer never touches the
simulator.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from hinav._types import FloatArray
from hinav.config import Bool, Config, NonNegFloat, NonNegInt, PosFloat, PosInt, UnitFloat
from hinav.core.collision import points_clearance
from hinav.core.geometry import wrap_angle
from hinav.core.models import Unicycle
from hinav.core.observation import Observation
from hinav.interfaces.types import StackContext
from hinav.planning.tracking import MovingObstacleTracker, TrackingConfig


class FaultKind(StrEnum):
    """The typed failures the monitor reports (the episode statuses of the same name)."""

    SENSOR = "sensor_fault"
    LOCALIZATION = "localization_fault"
    ACTUATION = "actuation_fault"
    CONTROLLER = "controller_fault"


class SafetyAction(StrEnum):
    """What the safety layer did to a command."""

    NONE = "none"
    SLOW = "slow"
    STOP = "stop"
    EVADE = "evade"  # a moving obstacle would reach the robot at rest: move out of its way
    TURN = "turn"  # only the command's turn in place: driving would get closer, turning not


@dataclass(frozen=True)
class Fault:
    """A detected fault: its kind, a one-line reason and when it was detected [s]."""

    kind: FaultKind
    reason: str
    time: float


MAX_ROLLOUT_STEPS = 400
"""Most samples of a stopping rollout (the sample step grows for robots slow to stop)."""

_SLIP_ALLOWANCE = 0.05  # [m] of the chord attributed to pose-estimate noise

FAILED_SOLVES = frozenset({"error", "max_iter", "infeasible", "deadline", "nonfinite"})
"""Tracker ``solver_status`` values that count as a failed solve."""


class SafetyConfig(Config):
    """``safety:``: the safety layer (on by default; see the module docstring)."""

    enabled: Bool = Field(True, description="Run the safety layer (false: the bare stack).")
    reaction_time: PosFloat | None = Field(
        None, le=5.0, description="Command held this long before braking; default 2 periods [s]."
    )
    stop_margin: NonNegFloat = Field(
        0.03, description="Clearance the stopping rollout must keep from obstacles [m]."
    )
    horizon: PosFloat = Field(
        1.0,
        le=10.0,
        description="Least rollout length, for moving obstacles (at rest after stopping) [s].",
    )
    step: PosFloat = Field(0.05, description="Rollout sample step [s].")
    speed_scales: PosInt = Field(
        11, ge=2, le=101, description="Candidate scales of the command: 1 .. 0 in this many [-]."
    )
    neighbor_radius: PosFloat = Field(
        0.15, description="A scan point needs a neighbour within this to count [m]."
    )
    min_neighbors: NonNegInt = Field(
        1, description="Neighbours a scan point needs to count (0: keep every point) [-]."
    )
    stale_scale: UnitFloat = Field(
        0.5, description="Speed cap (share of the command) while the scan is stale [-]."
    )
    track_moving: Bool = Field(
        True, description="Check moving obstacles along their velocity (own tracker if needed)."
    )
    near_moving: NonNegFloat = Field(
        0.6,
        description="Within this clearance of a moving obstacle the speed is capped at "
        "near_moving_speed (speed and separation monitoring; 0: off) [m].",
    )
    near_moving_speed: NonNegFloat = Field(
        0.15, description="Speed cap near a moving obstacle [m/s]."
    )
    evade: Bool = Field(
        True,
        description="Move out of the way of a moving obstacle that would hit the robot "
        "at rest (false: stop whatever comes).",
    )
    evade_horizon: PosFloat = Field(
        5.0, le=10.0, description="How far ahead a moving obstacle is followed to evade [s]."
    )
    evade_headings: PosInt = Field(
        8, ge=2, le=64, description="Escape headings, evenly spaced around the robot [-]."
    )
    evade_exit_margin: NonNegFloat = Field(
        0.1,
        description="While evading, standing still must keep this much more clearance "
        "before the evasion ends [m].",
    )
    evade_spread: NonNegFloat = Field(
        0.1,
        description="A moving obstacle's predicted position is uncertain by this much per "
        "second ahead: evading, the clearance from it is counted this much smaller [m/s].",
    )
    evade_speed_share: UnitFloat = Field(
        1.0,
        description="Escapes are predicted at this share of their speed at most (and at "
        "the share of the odometry the robot was seen to move, slip); they are sent at "
        "full speed [-].",
    )
    evade_corridor: NonNegFloat = Field(
        1.0,
        description="Escapes keep within this distance of the global path (or do not get "
        "farther from it than the robot is); 0: anywhere [m].",
    )
    evade_stick: NonNegFloat = Field(
        0.5,
        description="Last cycle's escape is kept unless another one meets the obstacle "
        "this much later [s].",
    )
    tracking: TrackingConfig = Field(
        default_factory=TrackingConfig, description="The own moving-obstacle tracker."
    )
    scan_timeout: PosFloat = Field(0.5, description="No valid scan this long: sensor_fault [s].")
    max_invalid_beams: UnitFloat = Field(
        0.5, description="A scan with a larger share of nan beams is not valid [-]."
    )
    max_pose_jump: PosFloat = Field(
        0.3, description="Pose moving this much beyond max_speed dt: localization_fault [m]."
    )
    max_yaw_jump: PosFloat = Field(
        0.5, description="Yaw turning this much beyond max_yaw_rate dt: localization_fault [rad]."
    )
    actuation_tolerance: PosFloat = Field(
        0.08, description="Speed mismatch tolerated between drive model and odometry [m/s]."
    )
    yaw_rate_tolerance: PosFloat = Field(
        0.3, description="Yaw-rate mismatch tolerated between drive model and odometry [rad/s]."
    )
    actuation_relative: UnitFloat = Field(
        0.25, description="... or this share of the command, whichever is larger [-]."
    )
    actuation_timeout: PosFloat = Field(
        1.0, description="A mismatch lasting this long: actuation_fault [s]."
    )
    slip_ratio: UnitFloat = Field(
        0.6, description="Moving less than this share of the odometry distance: slip [-]."
    )
    controller_timeout: PosFloat = Field(
        3.0, description="The tracker failing this long in a row: controller_fault [s]."
    )


@dataclass(frozen=True)
class SafetyVerdict:
    """The safety layer's decision for one cycle.

    Attributes:
        command: ``(2,)`` the command to send (v [m/s], omega [rad/s]).
        action: none, slow or stop.
        reason: Why (``""`` for none): ``obstacle``, ``moving_obstacle``, ``stale_scan``,
            ``unavoidable``, ``invalid_command`` or a fault kind.
        clearance: Least clearance [m] of the sent command's stopping rollout (``inf``
            with no obstacle in reach, ``nan`` when not computed).
        scale: The scale applied to the tracker's command [-].
        fault: The fault detected (this cycle or before), or ``None``.
    """

    command: FloatArray
    action: SafetyAction
    reason: str
    clearance: float
    scale: float
    fault: Fault | None = None

    def info(self) -> dict[str, float | int | str]:
        """Scalars for the log."""
        return {
            "safety": str(self.action),
            "safety_reason": self.reason,
            "safety_clearance": float(self.clearance),
            "safety_scale": float(self.scale),
            "fault": "" if self.fault is None else str(self.fault.kind),
        }


def drive_response(
    model: Unicycle, velocity: FloatArray, target: FloatArray, dt: float
) -> FloatArray:
    """The simulator's drive over ``dt``: the velocity moves towards ``target``.

    ``v`` changes by at most ``max_accel dt`` when speeding up and ``braking dt``
    otherwise, ``omega`` by at most ``max_yaw_accel dt``; the result is saturated to the
    speed and yaw-rate limits (:mod:`hinav.sim.simulator`'s physics step).

    Args:
        model: The robot model (limits).
        velocity: ``(..., 2)`` current (v [m/s], omega [rad/s]).
        target: ``(..., 2)`` commanded velocity, broadcastable to ``velocity``.
        dt: Step [s].

    Returns:
        ``(..., 2)`` the velocity after ``dt``.
    """
    lim = model.limits
    vel = np.asarray(velocity, dtype=float)
    tgt = np.broadcast_to(np.asarray(target, dtype=float), vel.shape)
    v, w = vel[..., 0], vel[..., 1]
    tv = tgt[..., 0]
    speeding_up = (np.abs(tv) > np.abs(v)) & (np.sign(tv) * np.sign(v) >= 0)
    a = np.where(speeding_up, lim.max_accel, lim.braking) * dt
    v_new = v + np.clip(tv - v, -a, a)
    dw = lim.max_yaw_accel * dt
    w_new = w + np.clip(tgt[..., 1] - w, -dw, dw)
    return np.asarray(model.saturate(np.stack([v_new, w_new], axis=-1)), dtype=float)


def velocity_profiles(
    model: Unicycle,
    velocity: FloatArray,
    commands: FloatArray,
    *,
    hold: float,
    step: float,
    steps: int,
) -> FloatArray:
    """Velocities ``(K, N + 1, 2)`` of the drive following each command for ``hold``
    seconds, then braking to rest, sampled every ``step`` seconds.

    The closed form of :func:`drive_response` applied step by step: each component ramps
    towards its target at its rate limit (``max_accel`` when ``v`` speeds up, ``braking``
    otherwise, ``max_yaw_accel`` for ``omega``) and stays there; ``omega`` is kept within
    the yaw-rate limit at each speed (a bicycle's steering limit).

    Args:
        model: The robot model (limits).
        velocity: ``(2,)`` measured (v [m/s], omega [rad/s]).
        commands: ``(K, 2)`` commands, saturated to the limits here.
        hold: Reaction time [s].
        step: Sample step [s].
        steps: Number of steps ``N``.
    """
    lim = model.limits
    cmds = np.asarray(model.saturate(np.asarray(commands, dtype=float)), dtype=float)
    v0, w0 = (float(x) for x in np.asarray(model.saturate(np.asarray(velocity, dtype=float))))
    n_hold = min(max(math.ceil(hold / step - 1e-9), 0), steps)
    t = step * np.arange(n_hold + 1)  # (H+1,) times of the holding phase
    tv, tw = cmds[:, 0:1], cmds[:, 1:2]
    # v: brake towards 0 (at ``braking``) while slowing down or reversing, then speed up
    # (at ``max_accel``) towards the target
    same_side = np.sign(tv) * np.sign(v0) >= 0
    t_zero = np.where(same_side, 0.0, abs(v0) / lim.braking)  # (K, 1) when v crosses 0
    slowing = np.where(same_side, np.clip(tv - v0, -lim.braking * t, lim.braking * t), 0.0)
    braking = math.copysign(1.0, v0) * np.maximum(abs(v0) - lim.braking * t, 0.0)
    rising = np.sign(tv) * np.minimum(np.abs(tv), lim.max_accel * np.maximum(t - t_zero, 0.0))
    speeding_up = same_side & (np.abs(tv) > abs(v0))
    v_hold = np.where(
        speeding_up,
        v0 + np.sign(tv) * np.minimum(np.abs(tv) - abs(v0), lim.max_accel * t),
        np.where(same_side, v0 + slowing, np.where(t < t_zero, braking, rising)),
    )  # (K, H+1)
    w_hold = w0 + np.clip(tw - w0, -lim.max_yaw_accel * t, lim.max_yaw_accel * t)
    tb = step * np.arange(1, steps - n_hold + 1)  # (N-H,) times since braking began
    v_end, w_end = v_hold[:, -1:], w_hold[:, -1:]
    v_brake = np.sign(v_end) * np.maximum(np.abs(v_end) - lim.braking * tb, 0.0)
    w_brake = np.sign(w_end) * np.maximum(np.abs(w_end) - lim.max_yaw_accel * tb, 0.0)
    v = np.concatenate([v_hold, v_brake], axis=1)
    w = np.concatenate([w_hold, w_brake], axis=1)
    w_max = model.yaw_rate_limit(v)
    return np.stack([v, np.clip(w, -w_max, w_max)], axis=-1)


def stopping_rollouts(
    model: Unicycle,
    pose: FloatArray,
    velocity: FloatArray,
    commands: FloatArray,
    *,
    hold: float,
    step: float,
    steps: int,
) -> FloatArray:
    """Poses of each command held for ``hold`` seconds, then a stop (braking to rest).

    The velocities are :func:`velocity_profiles`; poses are integrated exactly with the
    mean velocity of each step (exact for a constant acceleration).

    Args:
        model: The robot model.
        pose: ``(3,)`` start pose (x [m], y [m], yaw [rad]).
        velocity: ``(2,)`` measured velocity (v [m/s], omega [rad/s]).
        commands: ``(K, 2)`` candidate commands.
        hold: Reaction time [s].
        step: Sample step [s].
        steps: Number of steps ``N``.

    Returns:
        ``(K, N + 1, 3)`` poses; index 0 is ``pose``.
    """
    vel = velocity_profiles(model, velocity, commands, hold=hold, step=step, steps=steps)
    mean = 0.5 * (vel[:, 1:] + vel[:, :-1])
    return model.rollout(np.asarray(pose, dtype=float), mean, step)


def heading_rollouts(
    model: Unicycle,
    pose: FloatArray,
    velocity: FloatArray,
    speeds: FloatArray,
    headings: FloatArray,
    *,
    hold: float,
    step: float,
    steps: int,
) -> tuple[FloatArray, FloatArray]:
    """Escapes that turn to a world heading at a speed for ``hold`` seconds, then stop.

    Each escape drives at ``speeds[k]`` [m/s] and steers towards ``headings[k]`` [rad] as
    fast as the limits allow without overshooting: the commanded yaw rate is
    ``sign(e) min(max_yaw_rate, sqrt(2 max_yaw_accel |e|), |e| / step)`` for the heading
    error ``e``. The speed follows :func:`velocity_profiles` (closed form); the yaw rate is
    integrated step by step (it depends on the heading), with the drive's yaw-acceleration
    and yaw-rate limits; poses are integrated exactly with the mean velocity of each step.

    Args:
        model: The robot model.
        pose: ``(3,)`` start pose (x [m], y [m], yaw [rad]).
        velocity: ``(2,)`` measured velocity (v [m/s], omega [rad/s]).
        speeds: ``(K,)`` escape speeds [m/s].
        headings: ``(K,)`` escape headings in the world frame [rad].
        hold: How long the escape is driven before braking [s].
        step: Sample step [s].
        steps: Number of steps ``N``.

    Returns:
        ``(K, N + 1, 3)`` poses (index 0 is ``pose``) and ``(K, 2)`` the first command of
        each escape (v [m/s], omega [rad/s]).
    """
    lim = model.limits
    spd = np.asarray(speeds, dtype=float)
    k = len(spd)
    start = np.asarray(model.saturate(np.asarray(velocity, dtype=float)), dtype=float)
    cmds = np.column_stack([spd, np.zeros(k)])
    v = velocity_profiles(model, start, cmds, hold=hold, step=step, steps=steps)[:, :, 0]
    n_hold = min(max(math.ceil(hold / step - 1e-9), 0), steps)
    w_max = model.yaw_rate_limit(v)  # (K, N+1)
    dw = lim.max_yaw_accel * step
    w = np.empty((k, steps + 1))
    w[:, 0] = start[1]
    yaw = np.full(k, float(pose[2]))
    target = np.asarray(headings, dtype=float)
    first = np.zeros(k)
    for j in range(steps):
        if j < n_hold:
            e = wrap_angle(target - yaw)
            mag = np.minimum(np.sqrt(2.0 * lim.max_yaw_accel * np.abs(e)), np.abs(e) / step)
            cmd = np.sign(e) * np.minimum(lim.max_yaw_rate, mag)
            if j == 0:
                first = cmd
        else:
            cmd = np.zeros(k)
        nxt = np.clip(w[:, j] + np.clip(cmd - w[:, j], -dw, dw), -w_max[:, j + 1], w_max[:, j + 1])
        yaw = yaw + 0.5 * (w[:, j] + nxt) * step
        w[:, j + 1] = nxt
    vel = np.stack([v, w], axis=-1)
    mean = 0.5 * (vel[:, 1:] + vel[:, :-1])
    poses = model.rollout(np.asarray(pose, dtype=float), mean, step)
    first_cmd = np.asarray(model.saturate(np.column_stack([spd, first])), dtype=float)
    return poses, first_cmd


def moving_clearance(
    footprint: Any,
    poses: FloatArray,
    times: FloatArray,
    points: FloatArray,
    velocities: FloatArray,
) -> FloatArray:
    """Clearance [m] of poses ``(K, N + 1, 3)`` at ``times`` ``(N + 1,)`` [s] from points
    ``(M, 2)`` [m] moving at ``velocities`` ``(M, 2)`` [m/s] (exact at each sample)."""
    k, n = poses.shape[0], poses.shape[1]
    if len(points) == 0:
        return np.full((k, n), np.inf)
    moved = points[None, :, :] + times[:, None, None] * velocities[None, :, :]  # (N+1, M, 2)
    if footprint.radius is not None:
        diff = poses[:, :, None, :2] - moved[None, :, :, :]
        d = np.sqrt(np.einsum("knmi,knmi->knm", diff, diff)).min(axis=2)
        return np.asarray(np.maximum(d - footprint.radius, 0.0))
    out = np.empty((k, n))
    for j in range(n):
        out[:, j] = points_clearance(footprint, poses[:, j], moved[j])
    return out


def planner_movers(planner: Any) -> MovingObstacleTracker | None:
    """The planning layer's moving-obstacle tracker, if it has one and uses it."""
    movers = getattr(planner, "movers", None)
    config = getattr(planner, "config", None)
    if isinstance(movers, MovingObstacleTracker) and getattr(config, "track_moving", False):
        return movers
    return None


@dataclass
class _MonitorState:
    last_time: float | None = None
    last_pose: FloatArray | None = None
    last_velocity: FloatArray | None = None
    last_command: FloatArray = field(default_factory=lambda: np.zeros(2))
    first_time: float | None = None
    last_scan_time: float = -math.inf
    last_valid_scan: float | None = None
    model_velocity: FloatArray | None = None  # the drive model's velocity [m/s, rad/s]
    mismatch: float = 0.0  # [s] the drive has not followed the commands
    odometer: float = 0.0  # [m] distance by odometry
    trail: deque[tuple[float, FloatArray, float]] = field(default_factory=deque)
    failing_since: float | None = None
    drive_share: float = 1.0  # [-] pose displacement / odometry over the slip window


class SafetyLayer:
    """The safety layer and fault monitor; see the module docstring.

    Args:
        config: Parameters.
        context: Robot, control period.
        movers: The planning layer's moving-obstacle tracker (already updated each cycle
            by the planner), or ``None`` to run an own one.
    """

    name = "safety"

    def __init__(
        self,
        config: SafetyConfig,
        context: StackContext,
        movers: MovingObstacleTracker | None = None,
    ) -> None:
        self.config = config
        self.robot = context.robot
        self.model = context.robot.model
        self.period = float(context.control_period)
        lim = self.model.limits
        self.hold = float(config.reaction_time or 2.0 * self.period)
        speed = max(abs(lim.max_speed), abs(lim.min_speed))
        stop_time = speed / lim.braking
        duration = max(config.horizon, self.hold + stop_time + config.step)
        # a robot that brakes very weakly is checked with coarser samples, not more
        self.step = max(float(config.step), duration / MAX_ROLLOUT_STEPS)
        self.steps = max(math.ceil(duration / self.step), 1)
        self.times: FloatArray = self.step * np.arange(self.steps + 1, dtype=float)
        self.scales = np.linspace(1.0, 0.0, config.speed_scales)
        footprint = self.robot.footprint
        self.footprint = footprint
        r_c = footprint.circumscribed_radius
        turn = 0.0 if footprint.radius is not None else lim.max_yaw_rate * r_c
        self.gap = (speed + turn) * self.step
        self.margin = config.stop_margin + 0.5 * self.gap
        travel = speed * (self.hold + stop_time) + self.gap
        self.reach = r_c + travel + self.margin + 0.05
        self.shared_movers = movers
        self.own_movers = (
            MovingObstacleTracker(config.tracking)
            if movers is None and config.track_moving
            else None
        )
        # long enough to average out pose noise, short enough that a turn at the yaw-rate
        # limit keeps the chord above 0.84 of the arc
        self.slip_window = min(2.0, 2.0 / lim.max_yaw_rate)
        # evasion: escape commands held for evade_horizon, then a stop
        evade_duration = config.evade_horizon + stop_time
        self.evade_steps = min(max(math.ceil(evade_duration / self.step), 1), 2 * MAX_ROLLOUT_STEPS)
        self.evade_times: FloatArray = self.step * np.arange(self.evade_steps + 1, dtype=float)
        # escapes: two speeds (and two reversing ones), each towards evade_headings headings
        speeds = [0.5 * lim.max_speed, lim.max_speed]
        if lim.min_speed < 0:
            speeds += [0.5 * lim.min_speed, lim.min_speed]
        n_head = config.evade_headings
        offsets = 2.0 * math.pi * (np.arange(n_head) - n_head // 2) / n_head  # 0 in the middle
        grid = np.array([[v, o] for v in speeds for o in offsets])
        # gentlest first: slower, then a smaller turn
        self.escapes = grid[np.lexsort((np.abs(grid[:, 1]), np.abs(grid[:, 0])))]
        """``(E, 2)`` escapes: speed [m/s], heading relative to the robot's [rad]."""
        self._last_escape: tuple[float, float] | None = None  # (speed, world heading) sent
        self._stick = round(config.evade_stick / self.step)
        path = context.global_path
        self._path_tree = (
            cKDTree(path.resample(0.05).points)
            if config.evade_corridor > 0 and path.length > 0
            else None
        )
        self.crawl = 0.5 * speed
        """[m/s] A command this slow is as good as standing still: the evasion is consulted."""
        self.evade_reach = r_c + speed * (config.evade_horizon + stop_time) + self.margin + 0.05
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        self.fault: Fault | None = None
        self._m = _MonitorState()
        self._own_time = -math.inf
        if self.own_movers is not None:
            self.own_movers.reset()

    @property
    def faulted(self) -> bool:
        return self.fault is not None

    # ------------------------------------------------------------------ cycle
    def guard(
        self,
        obs: Observation,
        command: FloatArray,
        tracker_info: dict[str, float | int | str] | None = None,
    ) -> SafetyVerdict:
        """Check the inputs, then the tracker's ``command`` (2,); the command to send."""
        if self.fault is None:
            self.fault = self._monitor(obs, tracker_info or {})
        if self.fault is not None:
            verdict = SafetyVerdict(
                command=np.zeros(2),
                action=SafetyAction.STOP,
                reason=str(self.fault.kind),
                clearance=math.nan,
                scale=0.0,
                fault=self.fault,
            )
        else:
            verdict = self._check(obs, np.asarray(command, dtype=float).reshape(2))
        self._m.last_command = verdict.command.copy()
        return verdict

    # ------------------------------------------------------------------ monitor
    def _monitor(
        self, obs: Observation, tracker_info: dict[str, float | int | str]
    ) -> Fault | None:
        cfg = self.config
        m = self._m
        now = float(obs.time)
        lim = self.model.limits
        pose = np.asarray(obs.pose, dtype=float)
        vel = np.asarray(obs.velocity, dtype=float)
        if m.first_time is None:
            m.first_time = now
        if not np.all(np.isfinite(pose)):
            return Fault(FaultKind.LOCALIZATION, "the pose estimate is not finite", now)
        if not np.all(np.isfinite(vel)):
            return Fault(FaultKind.SENSOR, "odometry is not finite", now)
        dt = None if m.last_time is None else now - m.last_time
        if dt is not None and dt > 0 and m.last_pose is not None:
            jump = float(np.hypot(*(pose[:2] - m.last_pose[:2])))
            bound = max(abs(lim.max_speed), abs(lim.min_speed)) * dt + cfg.max_pose_jump
            if jump > bound:
                return Fault(
                    FaultKind.LOCALIZATION, f"the pose jumped {jump:.2f} m in {dt:.2f} s", now
                )
            turn = abs(float(wrap_angle(pose[2] - m.last_pose[2])))
            if turn > lim.max_yaw_rate * dt + cfg.max_yaw_jump:
                return Fault(
                    FaultKind.LOCALIZATION, f"the heading jumped {turn:.2f} rad in {dt:.2f} s", now
                )
        # scans: a new one whose beams are mostly valid
        scan = obs.scan
        fresh = scan.time > m.last_scan_time
        if fresh:
            m.last_scan_time = scan.time
            n = len(scan.ranges)
            invalid = int(np.count_nonzero(np.isnan(scan.ranges)))
            if (
                n > 0
                and invalid <= cfg.max_invalid_beams * n
                and np.all(np.isfinite(scan.sensor_pose))
            ):
                m.last_valid_scan = scan.time
        since = m.last_valid_scan if m.last_valid_scan is not None else m.first_time
        if now - since > cfg.scan_timeout + 1e-9:
            return Fault(FaultKind.SENSOR, f"no valid scan for {now - since:.2f} s", now)
        # the drive: does the odometry follow the commands sent? The expected velocity is
        # the drive model's response to the commands alone (open loop, from the first
        # measurement): a one-step prediction from each measurement would never see a
        # drive that persistently falls short by less than max_accel T.
        if m.model_velocity is None:
            m.model_velocity = vel.copy()
        elif dt is not None and dt > 0 and m.last_velocity is not None:
            expected = drive_response(self.model, m.model_velocity, m.last_command, dt)
            m.model_velocity = expected
            cmd = self.model.saturate(m.last_command)
            tol_v = max(cfg.actuation_tolerance, cfg.actuation_relative * abs(float(cmd[0])))
            tol_w = max(cfg.yaw_rate_tolerance, cfg.actuation_relative * abs(float(cmd[1])))
            off = abs(vel[0] - expected[0]) > tol_v or abs(vel[1] - expected[1]) > tol_w
            m.mismatch = m.mismatch + dt if off else 0.0
            if m.mismatch >= cfg.actuation_timeout - 1e-9:
                return Fault(
                    FaultKind.ACTUATION,
                    f"the drive does not follow the commands: ({vel[0]:.2f} m/s, "
                    f"{vel[1]:.2f} rad/s) for ({expected[0]:.2f}, {expected[1]:.2f})",
                    now,
                )
            m.odometer += 0.5 * (abs(float(vel[0])) + abs(float(m.last_velocity[0]))) * dt
        m.trail.append((now, pose[:2].copy(), m.odometer))
        while len(m.trail) > 1 and now - m.trail[1][0] >= self.slip_window - 1e-9:
            m.trail.popleft()
        t0, _, odo0 = m.trail[0]
        driven = m.odometer - odo0
        if now - t0 >= self.slip_window - 1e-9 and driven >= 0.3 and len(m.trail) >= 6:
            # chord between the means of the first and the last three estimates (noise)
            first = np.mean([p for _, p, _ in list(m.trail)[:3]], axis=0)
            last = np.mean([p for _, p, _ in list(m.trail)[-3:]], axis=0)
            drive_first = float(np.mean([o for _, _, o in list(m.trail)[:3]]))
            drive_last = float(np.mean([o for _, _, o in list(m.trail)[-3:]]))
            driven = drive_last - drive_first
            moved = float(np.hypot(*(last - first)))
            # how much of the odometry the body really moves (for the escapes' predictions)
            m.drive_share = min(max((moved + _SLIP_ALLOWANCE) / driven, 0.3), 1.0)
            if moved + _SLIP_ALLOWANCE < cfg.slip_ratio * driven:
                return Fault(
                    FaultKind.ACTUATION,
                    f"the robot moved {moved:.2f} m while the odometry drove {driven:.2f} m (slip)",
                    now,
                )
        # the tracker
        status = tracker_info.get("solver_status")
        if isinstance(status, str) and status in FAILED_SOLVES:
            if m.failing_since is None:
                m.failing_since = now
            if now - m.failing_since >= cfg.controller_timeout - 1e-9:
                return Fault(
                    FaultKind.CONTROLLER,
                    f"the tracker has failed for {now - m.failing_since:.1f} s ({status})",
                    now,
                )
        else:
            m.failing_since = None
        m.last_time, m.last_pose, m.last_velocity = now, pose.copy(), vel.copy()
        return None

    # ------------------------------------------------------------------ obstacles
    def _static_points(self, obs: Observation, reach: float) -> FloatArray:
        """Scan points ``(P, 2)`` [m] within ``reach`` [m] of the robot, without isolated
        ones."""
        with np.errstate(invalid="ignore"):
            pts = obs.scan.points()
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if not len(pts):
            return pts
        cfg = self.config
        d = np.hypot(pts[:, 0] - obs.pose[0], pts[:, 1] - obs.pose[1])
        inside = d <= reach + cfg.neighbor_radius
        near, d = pts[inside], d[inside]
        if cfg.min_neighbors > 0 and len(near):
            k = cfg.min_neighbors + 1
            if len(near) < k:
                return np.zeros((0, 2))
            dist, _ = cKDTree(near).query(near, k=k)
            keep = np.asarray(dist).reshape(len(near), k)[:, -1] <= cfg.neighbor_radius
            near, d = near[keep], d[keep]
        return np.asarray(near[d <= reach], dtype=float)

    def _movers(self, obs: Observation) -> MovingObstacleTracker | None:
        if not self.config.track_moving:
            return None
        if self.shared_movers is not None:
            return self.shared_movers
        own = self.own_movers
        assert own is not None
        scan = obs.scan
        if scan.time > self._own_time and np.all(np.isfinite(scan.sensor_pose)):
            self._own_time = scan.time
            own.update(scan.points(), scan.time, scan.sensor_pose[:2], scan.range_max)
        return own

    def _moving_points(
        self, movers: MovingObstacleTracker | None, obs: Observation, reach: float, duration: float
    ) -> tuple[FloatArray, FloatArray]:
        """Points ``(M, 2)`` [m] now and velocities ``(M, 2)`` [m/s] of the moving obstacles
        that can come within ``reach`` [m] of the robot within ``duration`` [s]."""
        if movers is None:
            return np.zeros((0, 2)), np.zeros((0, 2))
        pts: list[FloatArray] = []
        vels: list[FloatArray] = []
        for track in movers.moving():
            vel = np.asarray(track.velocity, dtype=float)
            p = np.asarray(track.points, dtype=float) + vel * max(obs.time - track.seen_at, 0.0)
            d = np.hypot(p[:, 0] - obs.pose[0], p[:, 1] - obs.pose[1])
            if np.min(d, initial=np.inf) > reach + float(np.hypot(*vel)) * duration:
                continue
            pts.append(p)
            vels.append(np.broadcast_to(vel, p.shape))
        if not pts:
            return np.zeros((0, 2)), np.zeros((0, 2))
        return np.vstack(pts), np.vstack(vels)

    # ------------------------------------------------------------------ check
    def _check(self, obs: Observation, command: FloatArray) -> SafetyVerdict:
        cfg = self.config
        if not np.all(np.isfinite(command)):
            return SafetyVerdict(np.zeros(2), SafetyAction.STOP, "invalid_command", math.nan, 0.0)
        scan = obs.scan
        n = len(scan.ranges)
        invalid = int(np.count_nonzero(np.isnan(scan.ranges)))
        stale = obs.time - scan.time > 1.5 * self.period + 1e-9 or (
            n > 0 and invalid > cfg.max_invalid_beams * n
        )
        cap = cfg.stale_scale if stale else 1.0
        cap_reason = "stale_scan"
        static = self._static_points(obs, self.reach)
        movers = self._movers(obs)
        moving, velocities = self._moving_points(movers, obs, self.reach, float(self.times[-1]))
        pose = np.asarray(obs.pose, dtype=float)
        speed = abs(float(command[0]))
        if cfg.near_moving > 0 and movers is not None and speed > cfg.near_moving_speed:
            r_c = self.footprint.circumscribed_radius
            close, _ = self._moving_points(movers, obs, r_c + cfg.near_moving, 0.0)
            near = float(points_clearance(self.footprint, pose, close)) if len(close) else math.inf
            if near < cfg.near_moving and cfg.near_moving_speed / speed < cap:
                cap = cfg.near_moving_speed / speed
                cap_reason = "moving_obstacle"
        scales = cap * self.scales
        candidates = scales[:, None] * command[None, :]
        # one more before the full stop: the command's turn alone (a robot inside the margin
        # can often turn away in place where any forward motion would get closer)
        turn = bool(command[0] != 0.0 and command[1] != 0.0)
        if turn:
            candidates = np.vstack([candidates[:-1], [[0.0, float(command[1])]], candidates[-1:]])
            scales = np.concatenate([scales[:-1], [0.0], scales[-1:]])
        rollouts = stopping_rollouts(
            self.model,
            pose,
            np.asarray(obs.velocity, dtype=float),
            candidates,
            hold=self.hold,
            step=self.step,
            steps=self.steps,
        )
        clear_static = points_clearance(self.footprint, rollouts, static)
        clear_moving = moving_clearance(self.footprint, rollouts, self.times, moving, velocities)
        clear = np.minimum(clear_static, clear_moving)
        worst = clear.min(axis=1)
        now_clear = float(clear[0, 0])
        if now_clear >= self.margin:
            need = self.margin
            ok = worst >= need
        elif now_clear > 0.0:  # already within the margin: do not get closer
            need = now_clear - 1e-4
            ok = worst >= need
        else:  # a point on the footprint: only a stop, or moving out of contact
            need = 0.0
            ok = (np.abs(candidates).sum(axis=1) == 0.0) | (clear[:, -1] > 0.0)
        if np.any(ok):
            k = int(np.argmax(ok))
            reason = ""
        else:  # nothing keeps the margin: the latest violation, then the most clearance,
            # then the slowest (on a tie a stop beats driving on)
            below = clear < need
            first = np.argmax(below, axis=1)
            k = int(np.lexsort((np.abs(candidates[:, 1]), scales, -worst, -first))[0])
            reason = "unavoidable"
        scale = float(scales[k])
        turning = turn and k == len(scales) - 2
        if k == 0 and (cap == 1.0 or not np.any(command != 0.0)):
            action = SafetyAction.NONE
        elif turning:
            action = SafetyAction.TURN
        elif scale == 0.0 or not np.any(command != 0.0):
            action = SafetyAction.STOP
        else:
            action = SafetyAction.SLOW
        if action is not SafetyAction.NONE and not reason:
            if k == 0:
                reason = cap_reason
            elif float(clear_static[0].min()) < need:
                reason = "obstacle"
            else:
                reason = "moving_obstacle"
        out = candidates[k].copy() if scale > 0.0 or turning else np.zeros(2)
        # about to stand still (a stop, a slowdown, the tracker braking, a crawl or a turn
        # in place): is that safe from the moving obstacles?
        velocity = np.asarray(obs.velocity, dtype=float)
        slowing = (
            abs(float(out[0])) < abs(float(velocity[0])) - 1e-3
            or not np.any(out != 0.0)
            or abs(float(out[0])) <= self.crawl
        )
        previous_escape, self._last_escape = self._last_escape, None
        evading = previous_escape is not None
        if cfg.evade and movers is not None and (slowing or evading or reason == "unavoidable"):
            escape = self._evade(obs, movers, need, out, previous_escape)
            if escape is not None:
                return escape
        return SafetyVerdict(out, action, reason, float(worst[k]), scale)

    def _evade(
        self,
        obs: Observation,
        movers: MovingObstacleTracker,
        need: float,
        command: FloatArray,
        previous_escape: tuple[float, float] | None = None,
    ) -> SafetyVerdict | None:
        """An escape command when a moving obstacle would reach the robot at rest.

        A stop and ``command`` (held for the reaction time, then a stop) are followed for
        ``evade_horizon`` seconds. When one of them keeps the margin all along (while
        evading: the margin plus ``evade_exit_margin``), there is nothing to evade:
        ``None``. Otherwise the escapes (:func:`heading_rollouts`: two speeds times
        ``evade_headings`` headings, and last cycle's escape, at its world heading) are
        held for ``evade_horizon`` seconds and then stop. The escape whose first contact
        on the movers' predicted paths comes latest (never, at best), then whose first
        contact with the spread taken off comes latest, then whose first margin violation
        does, is sent if it is better on those three than both the stop and ``command``:
        a stop that the prediction says a mover walks into loses to an escape it does not,
        even when the spread makes both touch (the spread only ranks); last cycle's escape counts
        ``evade_stick`` seconds later on all three (no dithering between escapes of nearly
        equal merit: the person's velocity is a noisy estimate) and wins a tie, then the
        gentlest (slower, then turning less), then the one with the most clearance.
        ``None`` when nothing is better.

        Escapes are predicted at the share of the odometry the robot was seen to move (the
        monitor's slip measurement, at most ``evade_speed_share``) and sent at full speed:
        one that only just outruns a person in the model fails on a drive that slips. The
        clearance from a moving obstacle is counted ``evade_spread t`` smaller at ``t``
        seconds ahead (its velocity is an estimate). Over the first second (the command
        check's horizon), the moving obstacles' current scan points also count as standing
        still (a person who stops); after that, only their predicted positions: an escape
        may pass behind a person.
        """
        duration = float(self.evade_times[-1])
        moving, velocities = self._moving_points(movers, obs, self.evade_reach, duration)
        if not len(moving):
            return None
        pose = np.asarray(obs.pose, dtype=float)
        velocity = np.asarray(obs.velocity, dtype=float)
        static = self._static_points(obs, self.evade_reach)
        if len(static):  # the movers' own returns: theirs is a moving obstacle's clearance
            d, _ = cKDTree(moving).query(static, k=1, distance_upper_bound=0.05)
            fixed_static, static = static, static[~np.isfinite(d)]
        else:
            fixed_static = static
        short = min(self.steps, self.evade_steps) + 1  # samples checked with them as static

        def clearance(rollouts: FloatArray) -> tuple[FloatArray, FloatArray]:
            """Clearance as predicted and with the mover's spread taken off."""
            fixed = points_clearance(self.footprint, rollouts, static)
            if len(fixed_static) > len(static):
                fixed[:, :short] = np.minimum(
                    fixed[:, :short],
                    points_clearance(self.footprint, rollouts[:, :short], fixed_static),
                )
            mover = moving_clearance(self.footprint, rollouts, self.evade_times, moving, velocities)
            spread = self.config.evade_spread * self.evade_times
            return np.minimum(fixed, mover), np.minimum(fixed, mover - spread)

        never = self.evade_steps + 1

        def merit(clear: FloatArray, need_: float) -> tuple[FloatArray, FloatArray]:
            below, touch = clear < need_, clear <= 0.0
            first = np.where(np.any(below, axis=1), np.argmax(below, axis=1), never)
            contact = np.where(np.any(touch, axis=1), np.argmax(touch, axis=1), never)
            return first, contact

        held = np.vstack(
            [
                stopping_rollouts(
                    self.model, pose, velocity, np.zeros((1, 2)),
                    hold=0.0, step=self.step, steps=self.evade_steps,
                ),
                stopping_rollouts(
                    self.model, pose, velocity, command[None, :],
                    hold=self.hold, step=self.step, steps=self.evade_steps,
                ),
            ]
        )  # fmt: skip
        held_nominal, held_clear = clearance(held)
        exit_need = need + (self.config.evade_exit_margin if previous_escape is not None else 0.0)
        if np.any(merit(held_clear, exit_need)[0] == never):  # standing still is safe
            return None
        speeds = self.escapes[:, 0]
        headings = pose[2] + self.escapes[:, 1]
        if previous_escape is not None:
            speeds = np.concatenate([[previous_escape[0]], speeds])
            headings = np.concatenate([[previous_escape[1]], headings])
        rollouts, commands = heading_rollouts(
            self.model,
            pose,
            velocity,
            min(self.config.evade_speed_share, self._m.drive_share) * speeds,
            headings,
            hold=self.config.evade_horizon,
            step=self.step,
            steps=self.evade_steps,
        )
        nominal, clear = clearance(rollouts)
        first, contact = merit(clear, need)
        hit = merit(nominal, 0.0)[1]  # contact as predicted, without the spread
        if self._path_tree is not None:  # leaving the corridor counts as a margin violation
            d_path = self._path_tree.query(rollouts[..., :2].reshape(-1, 2))[0]
            d_path = np.asarray(d_path).reshape(rollouts.shape[:2])
            out = d_path > max(self.config.evade_corridor, float(d_path[0, 0]) + 0.05)
            first = np.minimum(first, np.where(np.any(out, axis=1), np.argmax(out, axis=1), never))
        held_first, held_contact = merit(held_clear, need)
        held_hit = merit(held_nominal, 0.0)[1]
        worst = clear.min(axis=1)
        bonus = np.zeros(len(first), dtype=int)
        if previous_escape is not None:
            bonus[0] = self._stick
        index = np.arange(len(first))
        fresh = bonus == 0  # last cycle's escape first on a tie
        order = np.lexsort(
            (
                -worst,
                index,
                fresh,
                -np.minimum(first + bonus, never),
                -np.minimum(contact + bonus, never),
                -np.minimum(hit + bonus, never),
            )
        )
        best = int(order[0])
        if (int(hit[best]), int(contact[best]), int(first[best])) <= max(
            (int(held_hit[k]), int(held_contact[k]), int(held_first[k])) for k in (0, 1)
        ):
            return None
        self._last_escape = (float(speeds[best]), float(headings[best]))
        escape = np.array([speeds[best], commands[best, 1]])  # at full speed
        return SafetyVerdict(
            np.asarray(self.model.saturate(escape), dtype=float),
            SafetyAction.EVADE,
            "moving_obstacle",
            float(worst[best]),
            math.nan,
        )


def make_safety(
    config: SafetyConfig, context: StackContext, planner: Any = None
) -> SafetyLayer | None:
    """The safety layer for a stack (``None`` when ``config.enabled`` is false); it shares
    the planning layer's moving-obstacle tracker when there is one."""
    if not config.enabled:
        return None
    return SafetyLayer(config, context, movers=planner_movers(planner))


__all__ = [
    "FAILED_SOLVES",
    "Fault",
    "FaultKind",
    "SafetyAction",
    "SafetyConfig",
    "SafetyLayer",
    "SafetyVerdict",
    "drive_response",
    "heading_rollouts",
    "make_safety",
    "moving_clearance",
    "planner_movers",
    "stopping_rollouts",
    "velocity_profiles",
]
