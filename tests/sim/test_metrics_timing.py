"""The cycle-time metrics: percentiles and the cycles over the control period, by hand."""

from __future__ import annotations

import numpy as np

from hinav.sim.log import BASE_COLUMNS, EpisodeLog
from hinav.sim.metrics import episode_metrics


def _log(control_ms: list[float]) -> EpisodeLog:
    n = len(control_ms)
    cols = {c: np.zeros(n) for c in BASE_COLUMNS}
    cols["t"] = 0.1 * np.arange(n)
    cols["x"] = 0.03 * np.arange(n)
    cols["clearance"] = np.ones(n)
    return EpisodeLog(columns=cols, timing={"control_ms": np.asarray(control_ms, float)})


def test_overruns_count_the_cycles_over_the_control_period() -> None:
    ms = [5.0] * 97 + [99.9, 100.1, 900.0]  # two cycles over 100 ms
    m = episode_metrics(
        _log(ms), status="succeeded", time_s=10.0, path_length_m=3.0, control_period=0.1
    )
    assert m["control_ms_overruns"] == 2
    assert m["control_ms_max"] == 900.0
    assert m["control_ms_p99"] == np.percentile(ms, 99) and m["control_ms_p99"] > 100.0
    assert m["control_ms_mean"] == np.mean(ms)


def test_no_period_no_overrun_count() -> None:
    m = episode_metrics(_log([1.0, 2.0]), status="stuck", time_s=0.2, path_length_m=0.0)
    assert m["control_ms_overruns"] is None and m["control_ms_p99"] is not None


def test_deadline_overruns_count_the_cycles_a_stage_or_the_cycle_ran_over() -> None:
    from hinav.nav.deadlines import CycleBudget

    budget = CycleBudget()  # 25 ms cycle, 15 ms plan, 8 ms track, 2 ms safety
    cycles = [
        {"plan": 3.0, "track": 2.0, "safety": 0.5},  # within every budget
        {"plan": 16.0, "track": 2.0, "safety": 0.5},  # the planner over
        {"plan": 14.0, "track": 7.9, "safety": 1.9},  # each within, the cycle too (23.8)
        {"plan": 14.9, "track": 7.9, "safety": 3.0},  # safety over, and the cycle (25.8)
    ]
    rows = [budget.overruns(c, sum(c.values())) for c in cycles]
    log = _log([sum(c.values()) for c in cycles])
    for key in rows[0]:
        log.timing[key] = np.array([r[key] for r in rows])
    m = episode_metrics(log, status="succeeded", time_s=0.4, path_length_m=0.1)
    assert m["deadline_overruns"] == 2
    assert m["deadline_overruns_plan"] == 1 and m["deadline_overruns_safety"] == 1
    assert m["deadline_overruns_track"] == 0
    assert [r["deadline_overrun"] for r in rows] == [0.0, 1.0, 0.0, 1.0]


def test_an_episode_times_its_stages_and_counts_their_overruns() -> None:
    from hinav.scenario.spec import load_scenario
    from hinav.sim.episode import run_episode

    # a wall-clock replan budget of 1 ns: each cycle's replan stops after one DWA
    # evaluation and answers next cycle; the episode still runs (no timing asserted)
    scn = load_scenario("aisle-clear")
    res = run_episode(scn, planner_params={"search_deadline": 1e-9})
    for key in ("plan_ms", "track_ms", "safety_ms", "deadline_overrun"):
        assert key in res.log.timing and len(res.log.timing[key]) == len(res.log)
    assert set(np.unique(res.log.timing["deadline_overrun"])) <= {0.0, 1.0}
    assert res.log["dwa_evaluations"].max() <= 1
    assert res.metrics["deadline_overruns"] is not None
