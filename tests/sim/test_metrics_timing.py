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
