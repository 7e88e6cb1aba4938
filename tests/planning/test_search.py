"""Replans spread over cycles: a budgeted search returns what the whole search returns."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hinav.core.models import Footprint, Robot, RobotLimits, Unicycle
from hinav.planning.dwa import DWAConfig, DWAPlanner, LocalPathResult
from hinav.planning.perception import ObstacleView
from hinav.planning.search import BudgetedSearch, Search, run_search
from hinav.planning.states import (
    CycleFacts,
    Outcome,
    PlannerState,
    TransitionName,
    transition,
)

ROBOT = Robot(
    model=Unicycle(limits=RobotLimits(max_speed=0.3, max_accel=0.5, max_yaw_accel=2.0)),
    footprint=Footprint.circle(0.15),
    safety_margin=0.1,
)


def counting(units: int) -> Search[str]:
    """A search of ``units`` units of work, recording when each runs."""
    for _ in range(units):
        yield
    return f"done after {units}"


@pytest.mark.parametrize("units", [0, 1, 5, 12])
@pytest.mark.parametrize("budget", [1, 3, 5, None])
def test_a_budgeted_search_does_at_most_its_budget_per_cycle_and_returns_the_same(
    units: int, budget: int | None
) -> None:
    search = BudgetedSearch(counting(units))
    per_cycle = []
    while True:
        before = search.work
        done = search.advance(budget)
        per_cycle.append(search.work - before)
        if done:
            break
    assert search.result == run_search(counting(units)) == f"done after {units}"
    assert search.work == units == sum(per_cycle)
    assert all(w <= (budget or units) for w in per_cycle)
    # a search that fits its budget exactly ends in the cycle that did its last unit
    assert search.cycles == max(1, -(-units // (budget or max(units, 1))))


def test_a_deadline_stops_the_cycle_after_at_least_one_unit() -> None:
    search = BudgetedSearch(counting(4))
    assert not search.advance(None, deadline=0.0)  # already past: one unit, then stop
    assert search.work == 1
    while not search.advance(None, deadline=0.0):
        pass
    assert search.work == 4 and search.cycles == 4


def test_a_cancelled_search_is_done_without_a_result() -> None:
    search = BudgetedSearch(counting(4))
    search.advance(1)
    search.cancel()
    assert search.done and search.result is None and search.advance(1)


def boxes() -> np.ndarray:
    rng = np.random.default_rng(4)
    pts = [
        np.array([x, y]) + 0.25 * rng.standard_normal(2)
        for x, y in [(1.5, 0.1), (2.6, -0.6), (3.4, 0.7)]
    ]
    a = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    ring = 0.3 * np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.vstack([p + ring for p in pts])


SITUATIONS = [
    # (start pose, start velocity, sub-goal): straight, around a box, sideways, from rest
    (np.array([0.0, 0.0, 0.0]), np.array([0.3, 0.0]), np.array([4.5, 0.0])),
    (np.array([0.5, -0.4, 0.3]), np.array([0.2, 0.1]), np.array([3.0, 0.6])),
    (np.array([0.0, 0.5, -0.5]), np.array([0.0, 0.0]), np.array([2.2, -1.0])),
    (np.array([1.0, 0.0, 1.5]), np.array([0.1, -0.3]), np.array([4.0, -0.2])),
]


def same_result(a: LocalPathResult, b: LocalPathResult) -> bool:
    return (
        a.status == b.status
        and a.iterations == b.iterations
        and np.array_equal(a.poses, b.poses)
        and np.array_equal(a.commands, b.commands)
    )


@pytest.mark.parametrize("budget", [1, 2, 7])
@pytest.mark.parametrize("case", range(len(SITUATIONS)))
def test_a_local_path_generated_over_several_cycles_is_the_one_generated_at_once(
    case: int, budget: int
) -> None:
    pose, vel, goal = SITUATIONS[case]
    view = ObstacleView(points=boxes(), origin=pose[:2])
    dwa = DWAPlanner(DWAConfig(), ROBOT, 0.1)
    whole = dwa.generate_path(pose, vel, goal, view, vel)
    search = BudgetedSearch(dwa.path_search(pose, vel, goal, view, vel))
    while not search.advance(budget):
        pass
    assert search.result is not None and same_result(search.result, whole)
    assert search.work == whole.iterations  # one unit per DWA evaluation


def test_a_pending_replan_keeps_the_state_and_the_reference() -> None:
    for state in (PlannerState.NOMINAL, PlannerState.STOPPED, PlannerState.AVOIDANCE):
        facts = CycleFacts(blocked=True, retry_due=True, outcome=Outcome.PENDING)
        if state is PlannerState.AVOIDANCE:
            from hinav.planning.states import Trigger

            facts = CycleFacts(trigger=Trigger.DEVIATION, outcome=Outcome.PENDING)
        step = transition(state, facts)
        assert step == (state, TransitionName.PLANNING)
        assert step.state.mode is state.mode


@pytest.mark.loop
def test_aisle_with_a_budget_spreads_its_replans_over_cycles_and_never_exceeds_it() -> None:
    from hinav.scenario.spec import load_scenario
    from hinav.sim.episode import run_episode

    result = run_episode(load_scenario("aisle"), planner_params={"search_budget": 4}, trace=True)
    evals = np.asarray(result.log["dwa_evaluations"])
    assert evals.max() <= 4 and evals.sum() > 0
    assert np.any(result.log["mode"] == 1)  # avoidance: local paths were made
    assert str(result.status) != "collided"
    assert result.trace is not None
    pending = [e for e in result.trace if e.get("transition") == "planning"]
    finished = [e["replan"] for e in result.trace if e.get("replan", {}).get("cycles", 1) > 1]
    assert pending and finished
    # a replan that went on over cycles says how long it took, and never was more work
    # per cycle than the budget
    assert all(r["evaluations"] <= 4 * r["cycles"] for r in finished if "evaluations" in r)


@pytest.mark.loop
def test_the_local_paths_of_aisles_replans_are_the_same_generated_over_cycles() -> None:
    """Situations recorded from the default scenario: every local-path generation its
    replans ran, generated again at once and over cycles of 1 and 5 evaluations."""
    from hinav.scenario.spec import load_scenario

    scenario = load_scenario("aisle")
    recorded: list[tuple[Any, ...]] = []
    original = DWAPlanner.path_search

    def recording(self: DWAPlanner, *args: Any) -> Any:
        recorded.append((self, *[a.copy() if isinstance(a, np.ndarray) else a for a in args]))
        return original(self, *args)

    from hinav.sim.episode import run_episode

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(DWAPlanner, "path_search", recording)
        run_episode(scenario)
    assert len(recorded) >= 10
    for dwa, pose, vel, goal, view, last, _control, movers in recorded[
        :: max(len(recorded) // 12, 1)
    ]:
        whole = dwa.generate_path(pose, vel, goal, view, last, movers)
        for budget in (1, 5):
            search = BudgetedSearch(dwa.path_search(pose, vel, goal, view, last, None, movers))
            while not search.advance(budget):
                pass
            assert search.result is not None and same_result(search.result, whole)
