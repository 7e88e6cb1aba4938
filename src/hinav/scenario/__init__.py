"""Scenarios: the validated schema of a scenario file and the runtime objects built from it.

:mod:`hinav.scenario.spec` holds the schema (pydantic models) and its building into a
world, a robot and a global path; :mod:`hinav.scenario.stack` assembles the navigation
stack a scenario names. The simulator and the benchmarks sit above this package.
"""

from hinav.scenario.spec import (
    DEFAULT_SCENARIO,
    Scenario,
    ScenarioSpec,
    build_scenario,
    builtin_scenarios,
    load_scenario,
    resolve_scenario,
)

__all__ = [
    "DEFAULT_SCENARIO",
    "Scenario",
    "ScenarioSpec",
    "build_scenario",
    "builtin_scenarios",
    "load_scenario",
    "resolve_scenario",
]
