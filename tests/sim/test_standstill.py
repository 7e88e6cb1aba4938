"""``standstill_s``: time at rest that no safety stop, fault, goal or yield explains."""

from __future__ import annotations

import numpy as np

from hinav.sim.log import LogRecorder
from hinav.sim.metrics import episode_metrics


def _episode(rows: list[dict[str, float | str]]) -> dict[str, float]:
    rec = LogRecorder()
    for i, extra in enumerate(rows):
        row: dict[str, float | int | str] = {
            "t": 0.1 * i, "x": 0.0, "y": 0.0, "yaw": 0.0, "v": 0.2, "omega": 0.0,
            "cmd_v": 0.2, "cmd_omega": 0.0, "mode": 0.0, "ref_local": 0.0,
            "ref_version": 0.0, "ref_x": 0.0, "ref_y": 0.0, "err_x": 0.0, "err_y": 0.0,
            "gref_x": 0.0, "gref_y": 0.0, "gerr_x": 0.0, "gerr_y": 0.0, "clearance": 1.0,
            "safety": "none", "fault": "", "planner_state": "nominal",
        }  # fmt: skip
        row.update(extra)
        rec.add(row, {})
    log = rec.build({})
    n = len(rows)
    return episode_metrics(
        log, status="succeeded", time_s=0.1 * n, path_length_m=1.0, goal=(10.0, 0.0)
    )


def test_rests_of_half_a_second_or_more_count() -> None:
    still = {"v": 0.0, "omega": 0.004}
    rows = [{}] * 5 + [still] * 12 + [{}] * 3 + [still] * 4 + [{}] * 2 + [still] * 5
    m = _episode(rows)  # 1.2 s, then 0.4 s (a reversal: too short), then 0.5 s
    assert m["standstills"] == 2
    assert abs(m["standstill_s"] - 1.7) < 1e-9


def test_turning_in_place_is_not_rest() -> None:
    m = _episode([{"v": 0.0, "omega": 0.5}] * 20)
    assert m["standstill_s"] == 0.0 and m["standstills"] == 0


def test_safety_stops_faults_yielding_and_the_goal_are_excused() -> None:
    still = {"v": 0.0, "omega": 0.0}
    rows = (
        [{**still, "safety": "stop"}] * 10
        + [{**still, "fault": "actuation_fault"}] * 10
        + [{**still, "planner_state": "yield"}] * 10
        + [{**still, "x": 9.75}] * 10  # within goal_tolerance + 0.1 of the goal
        + [{**still, "planner_state": "stopped"}] * 10  # a retry loop: counts
    )
    m = _episode(rows)
    assert m["standstills"] == 1
    assert abs(m["standstill_s"] - 1.0) < 1e-9


def test_an_episode_reports_it() -> None:
    from hinav.scenario.spec import load_scenario
    from hinav.sim.episode import run_episode

    r = run_episode(load_scenario("aisle-clear"))
    assert r.metrics["standstill_s"] == 0.0 and r.metrics["standstills"] == 0
    assert np.isfinite(r.metrics["standstill_s"])
