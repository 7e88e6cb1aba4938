"""Small in-test scenarios for the conformance tests (a few seconds of simulated driving)."""

from __future__ import annotations

from typing import Any

from hinav.scenario.spec import Scenario, ScenarioSpec, build_scenario

OBSTACLE = {"circle": {"center": [3.0, 0.05], "radius": 0.2}}
"""A post 5 cm beside the route, half way: the straight line runs through it."""


def route(*, obstacle: bool = True) -> dict[str, Any]:
    """A 6 m straight route in a 4 m wide room, with :data:`OBSTACLE` on it (or clear)."""
    return {
        "name": "conformance" if obstacle else "conformance-clear",
        "robot": {"radius": 0.15, "max_speed": 0.3},
        "start": [0.0, 0.0, 0.0],
        "goal": [6.0, 0.0],
        "global_path": {"points": [[0.0, 0.0], [6.0, 0.0]]},
        "world": {"bounds": [-1.0, -2.0, 7.0, 2.0], "obstacles": [OBSTACLE] if obstacle else []},
        # no 0.1 m of progress in 8 s ends the episode as stuck (default 20 s)
        "sim": {"max_time": 40.0, "progress": {"distance": 0.1, "time": 8.0}},
    }


def scenario(*, obstacle: bool = True) -> Scenario:
    return build_scenario(ScenarioSpec.model_validate(route(obstacle=obstacle)))
