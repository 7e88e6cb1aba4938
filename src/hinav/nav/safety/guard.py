"""The command guard: can the robot still stop in time if it obeys the command?

The tracker's command ``(v, omega)`` is simulated forward over its stopping distance: the
drive follows the command for the reaction time (by default two control periods: the
next cycle's command, which could be a stop, takes effect one period later, and one more
period covers actuation latency), then brakes to rest at the deceleration limit, with
the drive model (:mod:`hinav.nav.safety.rollouts`), from the measured velocity. The
rollout lasts at least ``horizon`` seconds (the robot at rest after it stops) so that
moving obstacles that keep coming are seen. Every pose of the rollout is checked exactly
(:func:`~hinav.core.collision.points_clearance`, the robot's real footprint) against the
scan's points and the moving obstacles (:mod:`hinav.nav.safety.obstacles`), and accepted
when its clearance stays at or above the grid's margin (``stop_margin + gap / 2``).

Candidates are the command scaled by ``1, ..., 1/(n-1), 0`` (the curvature is kept), and
before the zero the command's yaw rate alone (a turn in place); the first acceptable one
is sent: ``none`` (unchanged), ``slow`` (scaled), ``turn`` or ``stop`` (zero, so the drive
brakes at its limit). When the robot is already within the margin, a candidate is
acceptable if it does not get closer. When no candidate is acceptable (a moving obstacle
that will reach the robot whatever it does), the one whose violation comes latest, then
the one that keeps the most clearance, then the slowest, is sent (reason
``unavoidable``). While the scan is stale (no new scan for 1.5 periods) or mostly
invalid, the speed is capped at ``stale_scale``; within ``near_moving`` of a moving
obstacle it is capped at ``near_moving_speed`` (speed and separation monitoring, as
ISO/TS 15066 asks of robots near people: a person who turns towards a robot close by is
met at a crawl, not at full speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hinav._types import FloatArray
from hinav.core.models import Footprint, Unicycle
from hinav.core.observation import Observation
from hinav.interfaces.movers import MovingObstacles
from hinav.nav.safety.config import SafetyAction, SafetyConfig, SafetyVerdict
from hinav.nav.safety.obstacles import MoverPoints, ScanPoints
from hinav.nav.safety.rollouts import (
    RolloutGrid,
    moving_clearance,
    static_clearance,
    stopping_rollouts,
)


@dataclass(frozen=True)
class Guarded:
    """The guard's answer for one command.

    Attributes:
        verdict: The command to send and why.
        need: The clearance [m] the accepted rollouts had to keep (the margin, or the
            clearance now when the robot is already within it).
        slowing: Whether the robot is about to stand still or slow down (a stop, a
            slowdown, a crawl, a turn in place) or nothing could be avoided: the case in
            which the evasion is consulted.
    """

    verdict: SafetyVerdict
    need: float
    slowing: bool


class CommandGuard:
    """Scales a finite command down until its stopping rollout keeps the margin.

    Args:
        config: Parameters.
        model: The robot model.
        footprint: The robot's footprint.
        grid: The rollouts' sampling and reach.
        period: Control period [s] (a scan older than 1.5 periods is stale).
    """

    def __init__(
        self,
        config: SafetyConfig,
        model: Unicycle,
        footprint: Footprint,
        grid: RolloutGrid,
        period: float,
    ) -> None:
        self.config = config
        self.model = model
        self.footprint = footprint
        self.grid = grid
        self.period = period
        self.scales = np.linspace(1.0, 0.0, config.speed_scales)
        self.crawl = 0.5 * grid.speed
        """[m/s] A command this slow is as good as standing still: the evasion is consulted."""

    def check(
        self,
        obs: Observation,
        command: FloatArray,
        movers: MovingObstacles | None,
        scan_points: ScanPoints | None = None,
        mover_points: MoverPoints | None = None,
    ) -> Guarded:
        """The verdict on a finite ``command`` ``(2,)`` against the scan and ``movers``
        (``scan_points``, ``mover_points``: the cycle's points of ``obs`` and ``movers``,
        shared with the evasion)."""
        cfg = self.config
        grid = self.grid
        scan = obs.scan
        n = len(scan.ranges)
        invalid = int(np.count_nonzero(np.isnan(scan.ranges)))
        stale = obs.time - scan.time > 1.5 * self.period + 1e-9 or (
            n > 0 and invalid > cfg.max_invalid_beams * n
        )
        cap = cfg.stale_scale if stale else 1.0
        cap_reason = "stale_scan"
        scan_points = scan_points if scan_points is not None else ScanPoints(obs, cfg)
        static = scan_points.within(grid.reach)
        if mover_points is None:
            mover_points = MoverPoints(movers, obs)
        moving, velocities = mover_points.within(grid.reach, float(grid.times[-1]))
        pose = np.asarray(obs.pose, dtype=float)
        speed = abs(float(command[0]))
        if cfg.near_moving > 0 and movers is not None and speed > cfg.near_moving_speed:
            r_c = self.footprint.circumscribed_radius
            close, _ = mover_points.within(r_c + cfg.near_moving, 0.0)
            near = float(static_clearance(self.footprint, pose, close)) if len(close) else math.inf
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
            hold=grid.hold,
            step=grid.step,
            steps=grid.steps,
        )
        clear_static = static_clearance(self.footprint, rollouts, static)
        clear_moving = moving_clearance(self.footprint, rollouts, grid.times, moving, velocities)
        clear = np.minimum(clear_static, clear_moving)
        worst = clear.min(axis=1)
        now_clear = float(clear[0, 0])
        if now_clear >= grid.margin:
            need = grid.margin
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
        verdict = SafetyVerdict(out, action, reason, float(worst[k]), scale)
        return Guarded(verdict, need, slowing or reason == "unavoidable")


__all__ = ["CommandGuard", "Guarded"]
