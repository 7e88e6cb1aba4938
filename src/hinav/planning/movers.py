"""The planning layer's movers: this cycle's prediction, who crosses the path, yielding.

Beyond the paper (see :mod:`hinav.planning.prediction` and :mod:`hinav.planning.
yielding`). Each cycle :meth:`MoverPlanning.view` predicts the tracked movers, decides
which of them cross the path the robot follows (and keeps that for ``yielding.memory``
seconds: a person slowing to turn round still crosses), and builds the view the planner
plans on: movers walking along the path are obstacles swept ahead and along their trail,
as before; crossing movers are left out of it, because the robot yields to them
(:meth:`MoverPlanning.decide`) and the DWA and the sub-goal selection check their
predicted discs in time. When the robot has yielded for ``yielding.patience`` without a
window, the movers it yields to count as obstacles for ``yielding.around_time`` (the
planner looks for a way round where they walk); when that replan finds none, it yields
again.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.models import RobotLimits
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.planning.config import PlannerConfig
from hinav.planning.perception import ObstacleView
from hinav.planning.prediction import MoverPrediction
from hinav.planning.states import PlannerState
from hinav.planning.tracking import MovingObstacleTracker, Track
from hinav.planning.yielding import YieldToMovers, YieldVerdict, crossing

STOPPED_TIME = 3.0
"""[s] Stopped this long with no way round the movers it goes round: yield to them."""


def drop_points(points: FloatArray, drop: FloatArray) -> FloatArray:
    """``points`` ``(P, 2)`` without those equal to one of ``drop`` ``(Q, 2)`` [m]."""
    if not len(points) or not len(drop):
        return points
    a = np.ascontiguousarray(points, dtype=float).view(np.complex128).ravel()
    b = np.ascontiguousarray(drop, dtype=float).view(np.complex128).ravel()
    return points[~np.isin(a, b)]


class MoverPlanning:
    """See the module docstring.

    Args:
        config: The planner's parameters (``prediction``, ``yielding``, ``tracking``).
        radius: The footprint's bounding radius [m].
        limits: The robot's limits (acceleration and braking).
    """

    def __init__(self, config: PlannerConfig, radius: float, limits: RobotLimits) -> None:
        self.config = config
        self.yielder = YieldToMovers(config.yielding, radius, limits.max_accel, limits.braking)
        self.prediction = MoverPrediction.empty()
        self.crossing = np.zeros(0, dtype=bool)
        self._tracks: list[Track] = []
        self._crossing_until: dict[int, float] = {}
        self._around_until: dict[int, float] = {}
        self._yield_until: dict[int, float] = {}
        self._stopped_since: float | None = None

    def reset(self) -> None:
        self.yielder.reset()
        self.prediction = MoverPrediction.empty()
        self.crossing = np.zeros(0, dtype=bool)
        self._tracks = []
        self._crossing_until = {}
        self._around_until = {}
        self._yield_until = {}
        self._stopped_since = None

    def view(
        self,
        view: ObstacleView,
        tracks: list[Track],
        obs: Observation,
        tracker: MovingObstacleTracker,
        path: Path,
        state: PlannerState,
    ) -> ObstacleView:
        """Predict ``tracks``, mark those crossing ``path``, and return the view to plan
        on (see the module docstring)."""
        cfg = self.config
        now = float(obs.time)
        self._tracks = tracks
        self.prediction = MoverPrediction.from_tracks(tracks, now, cfg.prediction)
        if cfg.yielding.enabled and tracks:
            angle = cfg.yielding.crossing_angle
            seen = crossing(self.prediction, path, angle, cfg.tracking.min_speed)
            for t, c in zip(tracks, seen, strict=True):
                if c:
                    self._crossing_until[t.ident] = now + cfg.yielding.memory
            self._crossing_until = {k: v for k, v in self._crossing_until.items() if v >= now}
            around = cfg.yielding.around_time
            if state is PlannerState.STOPPED:
                self._stopped_since = now if self._stopped_since is None else self._stopped_since
            else:
                self._stopped_since = None
            if self._stopped_since is not None and now - self._stopped_since >= STOPPED_TIME:
                # no way round them: yield to them for a while
                self._yield_until.update({k: now + around for k in self._around_until})
                self._around_until = {}
            self._around_until = {k: v for k, v in self._around_until.items() if v >= now}
            self._yield_until = {k: v for k, v in self._yield_until.items() if v >= now}
            hi = self.prediction.hi
            paces = np.zeros(len(tracks), dtype=bool) if hi is None else np.isfinite(hi)
            marks = []
            for t, pacing in zip(tracks, paces, strict=True):
                crosses = t.ident in self._crossing_until
                if crosses and pacing and t.ident not in self._yield_until:
                    # a person pacing to and fro across the way: go round where they walk
                    self._around_until.setdefault(t.ident, now + around)
                marks.append(crosses and t.ident not in self._around_until)
            self.crossing = np.array(marks, dtype=bool)
        else:
            self.crossing = np.zeros(len(tracks), dtype=bool)
        skip = {t.ident for t, c in zip(tracks, self.crossing, strict=True) if c}
        points = view.points
        if skip:
            points = drop_points(points, np.vstack([t.points for t in tracks if t.ident in skip]))
        predicted = tracker.predicted_points(skip)
        if len(predicted):
            points = np.vstack([points, predicted])
        if points is view.points:
            return view
        return ObstacleView(points=points, prior=view.prior, time=view.time, origin=view.origin)

    def decide(
        self,
        path: Path,
        s: float,
        speed_now: float,
        cruise: float,
        time: float,
        position: FloatArray | None = None,
    ) -> YieldVerdict:
        """Whether to yield on ``path`` at arc length ``s`` [m], at forward speed
        ``speed_now`` [m/s] with cruise speed ``cruise`` [m/s], at ``time`` [s], the robot
        at ``position`` ``(2,)`` [m]."""
        verdict = self.yielder.step(
            self.prediction, self.crossing, path, s, speed_now, cruise, time
        )
        if verdict.yielding and self.yielder.impatient(time):
            # no window for too long: plan around where they walk, for a while
            until = time + self.config.yielding.around_time
            for t, c in zip(self._tracks, self.crossing, strict=True):
                if c:
                    self._around_until[t.ident] = until
            self.yielder.reset()
        return verdict

    def trace(self) -> dict[str, Any]:
        """The decision trace's record of the movers this cycle."""
        return {**self.prediction.trace(), "crossing": self.crossing.tolist()}


__all__ = ["MoverPlanning", "drop_points"]
