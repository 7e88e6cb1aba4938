"""The planners hinav registers: the paper's improved DWA and its standard-DWA baseline."""

from __future__ import annotations

from typing import Any

from hinav.config import validate
from hinav.interfaces.registry import PLANNERS
from hinav.interfaces.types import StackContext
from hinav.planning.config import PlannerConfig
from hinav.planning.dwa import DWAConfig, DWAPlanner
from hinav.planning.layer import HierarchicalPlanner


def _make(name: str, default_subgoal: str, default_critics: str):  # type: ignore[no-untyped-def]
    def factory(params: dict[str, Any], context: StackContext) -> HierarchicalPlanner:
        config = validate(PlannerConfig, params, prefix="planner")
        dwa_params = {"critics": default_critics, **config.dwa}
        dwa_config = validate(DWAConfig, dwa_params, prefix="planner.dwa")
        dwa = DWAPlanner(dwa_config, context.robot, context.control_period)
        return HierarchicalPlanner(name, config, dwa, config.subgoal or default_subgoal, context)

    return factory


PLANNERS.register("dwa", help="Standard DWA local paths to fixed-interval sub-goals (baseline)")(
    _make("dwa", "fixed", "standard")
)
PLANNERS.register(
    "improved-dwa", help="The paper's improved DWA with adaptive sub-goals (proposed)"
)(_make("improved-dwa", "adaptive", "improved"))
