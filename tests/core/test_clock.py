"""The deadline clock leaves the garbage collector's pauses out."""

from __future__ import annotations

import gc
import time

from hinav.core import clock


def _heap(n: int = 400_000) -> list[list[int]]:
    return [[i] for i in range(n)]  # many tracked containers: a slow full collection


def test_a_full_collection_does_not_count() -> None:
    keep = _heap()
    wall0, cpu0, compute0 = time.perf_counter(), time.thread_time(), clock.compute_time()
    for _ in range(5):
        gc.collect()
    cpu = time.thread_time() - cpu0
    compute = clock.compute_time() - compute0
    assert len(keep) > 0
    assert cpu > 0.005, "the collections took measurable CPU time"
    assert compute < 0.2 * cpu  # the hook's own bookkeeping only
    assert time.perf_counter() - wall0 >= cpu * 0.5  # sanity: the clock is not wall time


def test_work_outside_the_collector_counts() -> None:
    compute0 = clock.compute_time()
    cpu0 = time.thread_time()
    total = 0
    while time.thread_time() - cpu0 < 0.02:
        total += sum(range(1000))
    assert total > 0
    assert clock.compute_time() - compute0 >= 0.015


def test_the_hook_is_installed_once() -> None:
    clock.install()
    clock.install()
    assert gc.callbacks.count(clock._on_gc) == 1
