"""Yielding to people who cross the robot's path: wait for the gap, then go.

Beyond the paper. A person crossing the aisle ahead is not an obstacle to plan around
(in a second they are somewhere else) but a conflict in time: the robot and the person
want the same place at the same moment. Each cycle the layer asks
:meth:`YieldToMovers.step` whether the robot, driving on along the path it follows (from
its speed now, accelerating at its limit up to the cruise speed), would come closer than
its footprint radius plus ``clearance`` to a crossing mover's predicted disc
(:class:`~hinav.planning.prediction.MoverPrediction`) within the prediction horizon.

* No conflict: drive on (the robot passes first when it clearly can).
* A conflict: *yield*. The robot stops at the farthest point of its path before the
  conflict that is out of every disc the mover is predicted to fill (its predicted way)
  by ``standoff``, slowing so it can stop there (reference speed ``sqrt(2 a d)`` for the
  distance ``d`` left, ``a`` half the braking limit), and waits.
* When the predicted window is open (no conflict for ``go_after`` seconds) it goes.
* A robot already in the mover's predicted way drives on out of it when that keeps it
  clear of the mover's predicted discs, else it stops as soon as it can (a stopped robot
  is what a person expects to walk round; the safety layer stays in charge of contact).

A mover is *crossing* when its velocity makes more than ``crossing_angle`` with the path
where it is nearest; a mover walking along the path (towards the robot, or ahead of it)
is an obstacle the local planner avoids, as any other. While yielding the planner's
state is reported as ``yield`` (``planner_state``): the progress checker counts it as
waiting, not as being stuck, and the metrics count it (``yield_s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from hinav._types import FloatArray
from hinav.config import Bool, Config, NonNegFloat, PosFloat
from hinav.core.path import Path
from hinav.planning.prediction import MoverPrediction

ONCOMING_ANGLE = 1.0
"""[rad] A mover walking towards the robot (against the path's direction) crosses the
path only when its velocity makes more than this with it (else it is avoided)."""

STOP_PREFERENCE = 0.05
"""[m] A robot in a mover's way drives on out of it only when that never touches the
mover's predicted discs and does not keep it this much closer to them than stopping."""


REJOIN_DISTANCE = 1.5
"""[m] A robot beside its path is taken to rejoin it over this much of the path."""


class YieldConfig(Config):
    """When and how the robot yields to a crossing mover."""

    enabled: Bool = Field(True, description="Yield to movers crossing the path.")
    crossing_angle: PosFloat = Field(
        0.6,
        le=1.5707963267948966,
        description="A mover whose velocity makes more than this with the path crosses "
        "it (yield); less, it walks along it (avoid) [rad].",
    )
    clearance: NonNegFloat = Field(
        0.2,
        le=2.0,
        description="Kept from a crossing mover's predicted disc beyond the footprint radius [m].",
    )
    standoff: NonNegFloat = Field(
        0.1, le=2.0, description="Wait this far out of the mover's predicted way [m]."
    )
    go_after: NonNegFloat = Field(
        1.0, le=5.0, description="Go once no conflict has been predicted for this long [s]."
    )
    memory: NonNegFloat = Field(
        2.0,
        le=30.0,
        description="A mover seen crossing counts as crossing this long after (a person "
        "slowing to turn round) [s].",
    )
    patience: PosFloat = Field(
        4.0,
        le=600.0,
        description="After yielding this long without a window, plan around the movers "
        "yielded to (where they have been and are going count as obstacles) for "
        "``around_time``; if no way round is found, yield again [s].",
    )
    around_time: PosFloat = Field(
        15.0, le=600.0, description="How long a way round the movers is tried [s]."
    )
    lookahead: PosFloat = Field(
        6.0,
        le=30.0,
        description="Check the robot's progress this far ahead in time (the movers hold "
        "still after the prediction horizon) [s].",
    )
    time_step: PosFloat = Field(0.1, ge=0.02, description="Sample the progress this often [s].")


@dataclass(frozen=True)
class YieldVerdict:
    """What :meth:`YieldToMovers.step` decided.

    Attributes:
        yielding: Whether the robot yields this cycle.
        speed: The reference speed to use [m/s] (the cruise speed when not yielding).
        s_stop: Where on the path it waits [m] (``nan`` when not yielding).
        conflict_time: Time [s] to the first predicted conflict (``inf``: none).
        mover: Index of the mover it yields to in the prediction, or ``-1``.
    """

    yielding: bool
    speed: float
    s_stop: float = math.nan
    conflict_time: float = math.inf
    mover: int = -1

    def trace(self) -> dict[str, float | int | bool]:
        return {
            "yielding": self.yielding,
            "speed": self.speed,
            "s_stop": self.s_stop,
            "conflict_time": self.conflict_time,
            "mover": self.mover,
        }


def crossing(prediction: MoverPrediction, path: Path, angle: float, min_speed: float) -> np.ndarray:
    """Which movers ``(M,)`` cross ``path``: faster than ``min_speed`` [m/s], their
    velocity more than ``angle`` [rad] off the path's direction where they are nearest
    (more than :data:`ONCOMING_ANGLE` for one walking against it, towards the robot)."""
    out = np.zeros(len(prediction), dtype=bool)
    for i, (c, v) in enumerate(zip(prediction.centers, prediction.velocities, strict=True)):
        speed = float(np.hypot(v[0], v[1]))
        if speed < min_speed:
            continue
        s = path.project(c).s
        heading = float(path.heading_at(s))
        along = (math.cos(heading) * v[0] + math.sin(heading) * v[1]) / speed
        # one walking at the robot crosses only when it comes more from the side: the robot
        # passes beside a person coming its way, it does not wait in front of them
        limit = angle if along >= 0.0 else max(angle, ONCOMING_ANGLE)
        out[i] = abs(along) < math.cos(limit)
    return out


class YieldToMovers:
    """The yielding behaviour; see the module docstring.

    Args:
        config: Its parameters.
        radius: The footprint's bounding radius [m].
        accel: The robot's acceleration limit [m/s^2].
        braking: Its braking limit [m/s^2].
    """

    def __init__(self, config: YieldConfig, radius: float, accel: float, braking: float) -> None:
        self.config = config
        self.radius = float(radius)
        self.accel = float(accel)
        self.braking = float(braking)
        self.clear_since: float | None = None
        self.active = False
        self.since: float | None = None  # [s] yielding without a break since then

    def reset(self) -> None:
        self.clear_since = None
        self.active = False
        self.since = None

    def impatient(self, time: float) -> bool:
        """Whether it has yielded for ``patience`` without a break by ``time`` [s]."""
        return self.since is not None and time - self.since >= self.config.patience

    def progress(self, v0: float, cruise: float) -> tuple[FloatArray, FloatArray]:
        """``(times (N,) [s], distances (N,) [m])`` of driving on from speed ``v0`` [m/s],
        accelerating at the limit to ``cruise`` [m/s]."""
        cfg = self.config
        t = np.arange(0.0, cfg.lookahead + 1e-9, cfg.time_step)
        v0 = min(max(v0, 0.0), cruise)
        a = max(self.accel, 1e-6)
        t_up = (cruise - v0) / a
        up = v0 * t + 0.5 * a * t * t
        cruise_d = v0 * t_up + 0.5 * a * t_up * t_up + cruise * (t - t_up)
        return t, np.where(t <= t_up, up, cruise_d)

    def step(
        self,
        prediction: MoverPrediction,
        movers: np.ndarray,
        path: Path,
        s_robot: float,
        speed_now: float,
        cruise: float,
        time: float,
        position: FloatArray | None = None,
    ) -> YieldVerdict:
        """This cycle's verdict.

        Args:
            prediction: The movers as predicted this cycle.
            movers: ``(M,)`` which of them to yield to (the crossing ones).
            path: The path the robot follows.
            s_robot: Its arc length on it [m].
            speed_now: Its forward speed [m/s].
            cruise: The cruise speed [m/s].
            time: The cycle's time [s].
            position: ``(2,)`` the robot's position [m]: a robot beside its path (after
                an avoidance) is checked where it is, rejoining the path over
                :data:`REJOIN_DISTANCE` (default: on the path).
        """
        cfg = self.config
        idle = YieldVerdict(False, cruise)
        if not cfg.enabled or not np.any(movers) or cruise <= 0.0:
            self.reset()
            return idle
        sub = prediction.subset(movers)
        ids = np.flatnonzero(movers)
        t, d = self.progress(speed_now, cruise)
        s = np.minimum(s_robot + d, path.length)
        on_path = path.point_at(s)
        offset = np.zeros(2)
        if position is not None:
            offset = np.asarray(position, dtype=float)[:2] - on_path[0]
        points = _beside(on_path, d, offset)
        keep = self.radius + cfg.clearance
        hit = sub.first_conflict(points, t, keep)
        if hit is None:
            if self.active:
                if self.clear_since is None:
                    self.clear_since = time
                if time - self.clear_since < cfg.go_after - 1e-9:
                    return YieldVerdict(True, 0.0, mover=-1)  # the window must stay open
            self.reset()
            return idle
        i, m = hit
        self.clear_since = None
        # wait where no predicted disc of the mover reaches (by the standoff)
        ahead = np.arange(s_robot, s[i] + 1e-9, 0.05)
        waits = _beside(path.point_at(ahead), ahead - s_robot, offset)
        free = sub.swept_clearance(waits) >= keep + cfg.standoff
        if not free[0]:
            # already in its way: stop as soon as it can or drive on out of it, whichever
            # keeps it farther from the mover's predicted discs
            v0 = max(speed_now, 0.0)
            s_brake = min(s_robot + v0 * v0 / (2.0 * max(self.braking, 1e-6)), path.length)
            at = np.array([s_brake])
            halt = np.broadcast_to(
                _beside(path.point_at(at), at - s_robot, offset)[0], points.shape
            )
            c_halt = float(sub.clearance(halt, t).min())
            c_go = float(sub.clearance(points, t).min())
            if c_go <= 0.0 or c_halt > c_go + STOP_PREFERENCE:
                self._start(time)
                return YieldVerdict(True, 0.0, s_brake, float(t[i]), int(ids[m]))
            self.reset()
            return YieldVerdict(False, cruise, conflict_time=float(t[i]), mover=int(ids[m]))
        blocked = np.flatnonzero(~free)
        last_free = int(blocked[0]) - 1 if len(blocked) else len(ahead) - 1
        s_stop = float(ahead[last_free])
        room = max(s_stop - s_robot, 0.0)
        v = min(cruise, math.sqrt(2.0 * 0.5 * self.braking * room))
        self._start(time)
        return YieldVerdict(True, v, s_stop, float(t[i]), int(ids[m]))

    def _start(self, time: float) -> None:
        self.active = True
        if self.since is None:
            self.since = time


def _beside(points: FloatArray, along: FloatArray, offset: FloatArray) -> FloatArray:
    """Where the robot is taken to be at path ``points`` ``(N, 2)`` [m] ``along``
    ``(N,)`` [m] ahead of it: shifted by its ``offset`` ``(2,)`` [m] from the path now,
    fading out over :data:`REJOIN_DISTANCE`."""
    fade = np.clip(1.0 - along / REJOIN_DISTANCE, 0.0, 1.0)
    return np.asarray(points + offset * fade[:, None])


__all__ = ["YieldConfig", "YieldToMovers", "YieldVerdict", "crossing"]
