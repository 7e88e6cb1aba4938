"""What every ``hinav perf`` module shares: the record type, the timer, the record maker."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hinav._types import FloatArray

PerfRecord = dict[str, Any]


def time_call(fn: Callable[[], Any], repeats: int, warmup: int = 2) -> FloatArray:
    """Wall-clock times [ms] of ``repeats`` calls of ``fn`` after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = 1e3 * (time.perf_counter() - t0)
    return out


def record(
    name: str, times: FloatArray, reference: FloatArray | None = None, **extra: Any
) -> PerfRecord:
    """A perf record from timings [ms] (and the reference's timings [ms])."""
    med = float(np.median(times))
    rec: PerfRecord = {
        "name": name,
        "median_ms": med,
        "p99_ms": float(np.percentile(times, 99)),
        "reference_median_ms": None,
        "ratio": None,
        "repeats": len(times),
    }
    if reference is not None:
        ref = float(np.median(reference))
        rec["reference_median_ms"] = ref
        rec["ratio"] = ref / med if med > 0 else None
    rec.update(extra)
    return rec


__all__ = ["PerfRecord", "record", "time_call"]
