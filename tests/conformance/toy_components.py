"""A toy planner, a toy controller and a toy critic: each is one class plus one
registration line, and is then selectable by name like the built-in ones
(``run_episode(..., planner="toy-straight")``, ``hinav run --controller toy-pursuit``,
``critics: {toy-straightness: 0.3}``). Imported only by tests/conformance/test_toys.py.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from hinav._types import FloatArray
from hinav.core.observation import Observation
from hinav.core.path import Path, ProjectionTracker
from hinav.interfaces.registry import CONTROLLERS, PLANNERS
from hinav.interfaces.types import (
    Mode,
    PlanOutput,
    Reference,
    ReferenceKind,
    StackContext,
    TrackerOutput,
)
from hinav.planning.critics.base import CRITICS, CriticInput


class ToyStraightPlanner:
    """Hands the tracker the global path at 80 % of the robot's top speed, always."""

    name = "toy-straight"

    def __init__(self, params: dict[str, Any], context: StackContext) -> None:
        self.speed = 0.8 * context.robot.limits.max_speed
        self.goal = context.goal_xy
        self._ref: Reference | None = None

    def reset(self, global_path: Path) -> None:
        self._ref = Reference(
            path=global_path, kind=ReferenceKind.GLOBAL, version=0, speed=self.speed, goal=self.goal
        )

    def moving_obstacles(self) -> None:
        return None  # it tracks nothing

    def plan(self, obs: Observation, *, trace: bool = False) -> PlanOutput:
        assert self._ref is not None, "reset() first"
        return PlanOutput(mode=Mode.NOMINAL, reference=self._ref, trace={} if trace else None)


class ToyPursuitTracker:
    """Pure pursuit: steer onto the reference point 0.5 m ahead, slow down at its end."""

    name = "toy-pursuit"
    lookahead = 0.5  # [m]

    def __init__(self, params: dict[str, Any], context: StackContext) -> None:
        self.model = context.robot.model
        self._proj = ProjectionTracker()

    def reset(self) -> None:
        self._proj.reset()

    def track(self, obs: Observation, ref: Reference) -> TrackerOutput:
        proj = self._proj.project(ref.path, obs.pose, ref.version, ref.s_hint)
        remaining = ref.path.length - proj.s
        target = ref.path.point_at(min(proj.s + self.lookahead, ref.path.length))
        dx, dy = target[0] - obs.pose[0], target[1] - obs.pose[1]
        alpha = np.arctan2(dy, dx) - obs.pose[2]
        v = min(ref.speed, max(remaining, 0.0)) if ref.speed > 0 else 0.0
        omega = 2.0 * v * np.sin(alpha) / self.lookahead
        return TrackerOutput(command=self.model.saturate(np.array([v, omega])))


class ToyStraightnessCritic:
    """DWA critic: the straighter the candidate (small |omega|), the better."""

    name = "toy-straightness"
    calls: ClassVar[int] = 0

    def score(self, data: CriticInput) -> FloatArray:
        type(self).calls += 1
        return np.asarray(1.0 / (1.0 + np.abs(data.controls[:, 1])))


PLANNERS.register("toy-straight", help="Toy: the global path at 80 % speed")(ToyStraightPlanner)
CONTROLLERS.register("toy-pursuit", help="Toy: pure pursuit")(ToyPursuitTracker)
CRITICS.register("toy-straightness", help="Toy: 1 / (1 + |omega|)")(ToyStraightnessCritic)
