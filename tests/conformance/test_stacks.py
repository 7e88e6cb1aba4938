"""Every registered planner x every registered controller on one short route.

The lists come from the registries (``PLANNERS.names()`` x ``CONTROLLERS.names()`` after
``load_components()``), so a newly registered component is tested without editing this file.
The route (:mod:`scenes`) is 6 m straight with a post on the line half way. Every stack must
end with a final status, log finite poses and commands and never touch the post or a wall.
A stack whose planning layer plans around obstacles (it enters avoidance mode) must reach
the goal; a stack that only tracks the global path must stop short of the post (``stuck``).
"""

from __future__ import annotations

import numpy as np
import pytest
from scenes import OBSTACLE, scenario

from hinav.interfaces.registry import CONTROLLERS, PLANNERS
from hinav.scenario.stack import load_components
from hinav.sim.episode import run_episode
from hinav.sim.simulator import Status

load_components()
STACKS = [(p, c) for p in PLANNERS.names() for c in CONTROLLERS.names()]

KNOWN_FAILURES = {
    ("dwa", "dwa-direct"): "the baseline DWA's local paths, tracked by the direct DWA, "
    "wander to the wall and end stuck (y up to 1.1 m)",
}
"""Stacks that do not yet meet the contract (strict xfail: fixing one fails the test)."""

FINITE = ("t", "x", "y", "yaw", "v", "omega", "cmd_v", "cmd_omega", "clearance")
"""Log columns that are finite in every cycle (a component's info columns are NaN in the
cycles it did not report them)."""


def test_every_component_is_in_a_stack() -> None:
    assert len(PLANNERS) >= 3 and len(CONTROLLERS) >= 4
    assert {p for p, _ in STACKS} == set(PLANNERS.names())
    assert {c for _, c in STACKS} == set(CONTROLLERS.names())


@pytest.mark.parametrize(
    ("planner", "controller"),
    [
        pytest.param(
            *stack,
            marks=[pytest.mark.xfail(strict=True, reason=KNOWN_FAILURES[stack])]
            if stack in KNOWN_FAILURES
            else [],
        )
        for stack in STACKS
    ],
)
def test_stack_meets_the_episode_contract(planner: str, controller: str) -> None:
    result = run_episode(scenario(), planner=planner, controller=controller, seed=0)
    assert result.planner == planner and result.controller == controller
    status = Status(result.status)  # a member of the public status enum
    assert status is not Status.RUNNING
    log = result.log
    n = len(log["t"])
    assert n > 10
    for name in FINITE:
        column = np.asarray(log[name], dtype=float)
        assert column.shape == (n,), name
        assert np.all(np.isfinite(column)), f"{name} not finite"
    assert np.all(np.diff(log["t"]) > 0)
    # never in contact with the post or the walls
    assert status is not Status.COLLIDED, result.metrics
    assert result.metrics["min_clearance_m"] > 0.0
    post = np.hypot(log["x"] - OBSTACLE["circle"]["center"][0], log["y"] - 0.05)
    assert np.min(post) > 0.2 + 0.15
    if np.any(np.asarray(log["mode"]) > 0):
        # the planning layer planned around the post: the stack must get there
        assert status is Status.SUCCEEDED, result.metrics
        assert np.max(np.abs(log["y"])) > 0.2
    elif status is not Status.SUCCEEDED:
        # global-path tracking only: the safety layer holds the robot before the post
        assert status is Status.STUCK, result.metrics
        assert np.max(log["x"]) < OBSTACLE["circle"]["center"][0]
