"""The ``loop`` group of ``hinav perf`` returns well-formed records (timings not asserted)."""

from __future__ import annotations

import math

import pytest

from hinav.bench.perf import run_perf
from hinav.bench.perf_loop import TRACKER_HORIZON, closed_loop_record, tracker_step_record

CONTRACT = {"name", "median_ms", "p99_ms", "reference_median_ms", "ratio"}


def test_tracker_step_record_times_the_step_and_its_solve() -> None:
    r = tracker_step_record(repeats=6, seed=1)
    assert set(r) >= CONTRACT
    assert r["name"] == f"mpc_tracker_step_np{TRACKER_HORIZON}" == "mpc_tracker_step_np20"
    assert r["np"] == 20 and r["repeats"] == 6
    assert 0 < r["solve_median_ms"] < r["median_ms"] <= r["p99_ms"]
    assert r["wrapper_median_ms"] > 0
    # the step contains the solve, so the ratio of the medians is above 1
    assert r["step_over_solve"] == pytest.approx(r["median_ms"] / r["solve_median_ms"])
    assert r["step_over_solve"] > 1.0


def test_closed_loop_record_splits_the_cpu_time() -> None:
    r = closed_loop_record("aisle", max_time=1.0)
    assert set(r) >= CONTRACT
    assert r["name"] == "closed_loop_aisle"
    assert r["repeats"] == 10  # cycles of 0.1 s in 1 s
    assert r["sim_time_s"] == pytest.approx(1.0)
    assert r["status"] == "timeout"
    assert r["cpu_s"] > 0 and r["rtf_cpu"] == pytest.approx(r["sim_time_s"] / r["cpu_s"])
    assert r["median_ms"] == pytest.approx(1e3 * r["cpu_s"] / r["repeats"])
    shares = [r[f"{p}_share"] for p in ("sim", "planner", "tracker", "safety")]
    assert all(0.0 < s < 1.0 for s in shares)
    assert math.isclose(sum(shares) + r["other_share"], 1.0)
    assert r["other_share"] > 0.0


def test_the_instrumentation_is_removed_afterwards() -> None:
    from hinav.scenario.stack import build_navigator
    from hinav.sim import episode
    from hinav.sim.simulator import Simulator

    closed_loop_record("aisle", max_time=0.2)
    assert getattr(episode, "build_navigator") is build_navigator  # noqa: B009
    assert getattr(episode, "Simulator") is Simulator  # noqa: B009


def test_run_perf_has_a_loop_group(monkeypatch: pytest.MonkeyPatch) -> None:
    import hinav.bench.perf_loop as perf_loop

    monkeypatch.setattr(perf_loop, "closed_loop_record", lambda *a, **k: {"name": "cl"})
    names = [r["name"] for r in run_perf(repeats=5, only={"loop"})]
    assert names == ["mpc_tracker_step_np20", "cl"]
