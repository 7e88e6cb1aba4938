"""The planners hinav registers: the paper's improved DWA and its standard-DWA baseline.

Each registers its config model: :class:`PlannerConfig` with the planner's defaults (the
sub-goal selector and the DWA's critics).
"""

from __future__ import annotations

from typing import Any

from pydantic import Field

from hinav.config import Bool, validate
from hinav.interfaces.registry import PLANNERS
from hinav.interfaces.types import StackContext
from hinav.planning.config import PlannerConfig
from hinav.planning.dwa import DWAPlanner
from hinav.planning.layer import HierarchicalPlanner


class ImprovedDWAConfig(PlannerConfig):
    """``improved-dwa``: adaptive sub-goals, the improved critics (eq. 11)."""

    default_subgoal = "adaptive"
    default_critics = "improved"


class StandardDWAConfig(PlannerConfig):
    """``dwa``: fixed-interval sub-goals, the standard critics (eq. 5); no grid-planned
    detour (the baseline's failures are its own)."""

    default_subgoal = "fixed"
    default_critics = "standard"
    detour: Bool = Field(
        False, description="Grid-planned detour after failed replans (off: the baseline) [-]."
    )


def _make(name: str, model: type[PlannerConfig]):  # type: ignore[no-untyped-def]
    def factory(params: dict[str, Any], context: StackContext) -> HierarchicalPlanner:
        config = validate(model, params, prefix="planner")
        dwa = DWAPlanner(config.dwa, context.robot, context.control_period)
        return HierarchicalPlanner(name, config, dwa, config.selector(), context)

    return factory


PLANNERS.register(
    "dwa",
    help="Standard DWA local paths to fixed-interval sub-goals (baseline)",
    config=StandardDWAConfig,
)(_make("dwa", StandardDWAConfig))
PLANNERS.register(
    "improved-dwa",
    help="The paper's improved DWA with adaptive sub-goals (proposed)",
    config=ImprovedDWAConfig,
)(_make("improved-dwa", ImprovedDWAConfig))
