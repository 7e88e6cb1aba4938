"""Registries of the stack's swappable parts, filled by the modules that define them.

A factory takes ``(params: dict, context: StackContext)`` and returns the component; its
parameters are validated against the component's own config model, registered with it
(``@PLANNERS.register(name, config=Model)``), so a wrong key in a scenario's ``planner:``
or ``controller:`` section names its path when the scenario is validated.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hinav.interfaces.types import PlanningLayer, StackContext, Tracker
from hinav.registry import Registry

PlannerFactory = Callable[[dict[str, Any], StackContext], PlanningLayer]
TrackerFactory = Callable[[dict[str, Any], StackContext], Tracker]

PLANNERS: Registry[PlannerFactory] = Registry("planner")
CONTROLLERS: Registry[TrackerFactory] = Registry("controller")
