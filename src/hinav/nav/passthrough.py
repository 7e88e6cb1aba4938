"""The trivial planning layer: always track the global path (no local planning)."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from hinav.config import Config, PosFloat, validate
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.interfaces.planning import ReferenceKind
from hinav.interfaces.registry import PLANNERS
from hinav.interfaces.types import Mode, PlanOutput, Reference, StackContext


class GlobalOnlyConfig(Config):
    speed: PosFloat | None = Field(None, description="Cruise speed [m/s]; default max_speed.")


class GlobalOnly:
    """Nominal mode forever: the reference is the global path."""

    name = "none"

    def __init__(self, config: GlobalOnlyConfig, context: StackContext) -> None:
        self.speed = config.speed or context.robot.limits.max_speed
        self.goal = context.goal_xy
        self._ref: Reference | None = None

    def reset(self, global_path: Path) -> None:
        self._ref = Reference(
            path=global_path, kind=ReferenceKind.GLOBAL, version=0, speed=self.speed, goal=self.goal
        )

    def set_global_path(self, global_path: Path, obs: Observation) -> None:
        """Track a new global path from now on (a new reference version)."""
        assert self._ref is not None, "reset() first"
        self._ref = Reference(
            path=global_path,
            kind=ReferenceKind.GLOBAL,
            version=self._ref.version + 1,
            speed=self.speed,
            goal=self.goal,
        )

    def plan(self, obs: Observation, *, trace: bool = False) -> PlanOutput:
        assert self._ref is not None, "reset() first"
        return PlanOutput(mode=Mode.NOMINAL, reference=self._ref, trace={} if trace else None)

    def moving_obstacles(self) -> None:
        """No moving obstacles are tracked here."""
        return None


@PLANNERS.register(
    "none", help="No local planning: track the global path only", config=GlobalOnlyConfig
)
def make_global_only(params: dict[str, Any], context: StackContext) -> GlobalOnly:
    return GlobalOnly(validate(GlobalOnlyConfig, params, prefix="planner"), context)
