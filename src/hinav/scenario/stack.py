"""Build a navigation stack (planning layer + tracker) for a scenario by name.

The default stack of ``hinav run`` is :data:`DEFAULT_PLANNER` + :data:`DEFAULT_CONTROLLER`.
Parameters come from the scenario's ``planner:`` / ``controller:`` sections when those
sections name the chosen component (or name none), and can be overridden by the caller.
Every stack ends in the safety layer (:mod:`hinav.nav.safety`) configured by the
scenario's ``safety:`` section, which is on unless that section says ``enabled: false``,
and, when the ``replanning:`` section enables it and the scenario has a prior map, the
global replanning on a costmap from the scan (:mod:`hinav.nav.replanning`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

import numpy as np

from hinav.core.path import Path
from hinav.errors import InputError, PlanningError
from hinav.interfaces.registry import CONTROLLERS, PLANNERS
from hinav.interfaces.types import StackContext
from hinav.nav.navigator import Navigator
from hinav.nav.replanning import make_replanner
from hinav.nav.safety import make_safety
from hinav.scenario.spec import ComponentSpec, Scenario

if TYPE_CHECKING:
    from hinav.planning.costmap import InflationConfig

DEFAULT_PLANNER = "improved-dwa"
DEFAULT_CONTROLLER = "adaptive-mpc"

# Modules whose import registers planners and controllers.
_COMPONENT_MODULES = (
    "hinav.nav.passthrough",
    "hinav.planning.planners",
    "hinav.control.pid",
    "hinav.control.dwa_direct",
    "hinav.control.mpc.tracker",
)


def load_components() -> None:
    """Import every module that registers a planner or controller (idempotent)."""
    for name in _COMPONENT_MODULES:
        importlib.import_module(name)


def _params(
    section: ComponentSpec, chosen: str, overrides: dict[str, Any] | None
) -> dict[str, Any]:
    params = dict(section.params) if section.name in (None, chosen) else {}
    params.update(overrides or {})
    return params


def chosen_names(
    scenario: Scenario, planner: str | None = None, controller: str | None = None
) -> tuple[str, str]:
    """The planner and controller names in effect: argument, else scenario, else default."""
    p = planner or scenario.spec.planner.name or DEFAULT_PLANNER
    c = controller or scenario.spec.controller.name or DEFAULT_CONTROLLER
    return p, c


def plan_scenario_path(
    scenario: Scenario, inflation: InflationConfig | None = None, source: str | None = None
) -> Path:
    """A global path planned by A* on the scenario's prior map (else its world map) with
    ``inflation`` (nav2's defaults if ``None``), keeping the robot's safety margin from the
    obstacles where the map allows, resampled at the scenario's spacing.

    Raises:
        InputError: No map, or no path (exit 2), naming ``source`` (default: the scenario's).
    """
    grid = scenario.prior_grid if scenario.prior_grid is not None else scenario.world.grid
    src = source if source is not None else scenario.source
    if grid is None:  # pragma: no cover - build_scenario always gives a path then
        raise InputError(
            "no global path and no map to plan one on", source=src, field="global_path"
        )
    from hinav.planning.global_planner import plan_global_path

    robot = scenario.robot
    try:
        path = plan_global_path(
            grid,
            robot.footprint,
            scenario.start,
            scenario.goal,
            inflation,
            margin=robot.safety_margin,
        )
    except PlanningError as exc:
        raise InputError(str(exc), source=src, field="global_path") from None
    return path.resample(scenario.spec.global_path.spacing)


def resolve_global_path(scenario: Scenario) -> Path:
    """The scenario's global path, or one planned on its map (:func:`plan_scenario_path`)."""
    if scenario.global_path is not None:
        return scenario.global_path
    return plan_scenario_path(scenario)


def build_context(scenario: Scenario, global_path: Path, seed: int) -> StackContext:
    prior = None
    if scenario.prior_grid is not None:
        from hinav.core.distance import DistanceField

        prior = DistanceField(scenario.prior_grid)
    return StackContext(
        robot=scenario.robot,
        global_path=global_path,
        goal=np.asarray(scenario.goal, dtype=float),
        control_period=scenario.spec.sim.control_period,
        prior=prior,
        seed=seed,
        goal_tolerance=scenario.spec.sim.goal_tolerance,
    )


def build_navigator(
    scenario: Scenario,
    *,
    planner: str | None = None,
    controller: str | None = None,
    planner_params: dict[str, Any] | None = None,
    controller_params: dict[str, Any] | None = None,
    global_path: Path | None = None,
    seed: int = 0,
) -> Navigator:
    """A ready :class:`Navigator` for ``scenario`` with the named components, followed by
    the safety layer of the scenario's ``safety:`` section (on by default)."""
    load_components()
    p_name, c_name = chosen_names(scenario, planner, controller)
    p_factory = PLANNERS.get(p_name, field="planner.name")
    c_factory = CONTROLLERS.get(c_name, field="controller.name")
    path = global_path if global_path is not None else resolve_global_path(scenario)
    context = build_context(scenario, path, seed)
    try:
        layer = p_factory(_params(scenario.spec.planner, p_name, planner_params), context)
        tracker = c_factory(_params(scenario.spec.controller, c_name, controller_params), context)
    except InputError as exc:  # name the file the bad parameter came from
        from_file = planner_params is None and controller_params is None
        if exc.source is not None or scenario.source is None or not from_file:
            raise
        raise InputError(exc.reason, source=scenario.source, field=exc.field) from None
    safety = make_safety(scenario.spec.safety, context)
    replanner = make_replanner(
        scenario.spec.replanning,
        scenario.prior_grid,
        scenario.robot,
        scenario.goal,
        scenario.spec.global_path.spacing,
    )
    return Navigator(layer, tracker, path, safety=safety, replanner=replanner)
