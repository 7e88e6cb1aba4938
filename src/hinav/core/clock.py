"""A compute clock for deadlines: the thread's CPU time without the garbage collector.

Deadlines that change what the robot does (the MPC's ``deadline_ms``) are measured on the
solving thread's CPU time, so that a process preempted on a loaded machine does not miss
them. That alone is not enough for the same seed to give the same log: CPython's cyclic
garbage collector runs inside whichever call happens to allocate when a generation's
threshold is crossed, and a full (generation 2) collection over a process holding a long
episode's logs and traces takes tens of milliseconds. When did depends on everything the
process allocated before (earlier episodes, a decision trace, the test that ran first),
not on the episode. :func:`compute_time` leaves those pauses out: it is
``time.thread_time()`` minus the collector's CPU time in the calling thread, measured by a
:data:`gc.callbacks` hook installed on import.
"""

from __future__ import annotations

import gc
import threading
import time
from typing import Any

_collected: dict[int, float] = {}
"""Per thread: CPU time [s] spent in the garbage collector so far."""

_started: dict[int, float] = {}
"""Per thread: the thread CPU time [s] at which the running collection started."""


def _on_gc(phase: str, info: dict[str, Any]) -> None:
    tid = threading.get_ident()
    now = time.thread_time()
    if phase == "start":
        _started[tid] = now
        return
    began = _started.pop(tid, None)
    if began is not None:
        _collected[tid] = _collected.get(tid, 0.0) + (now - began)


def install() -> None:
    """Hook the collector (idempotent; done on import)."""
    if _on_gc not in gc.callbacks:
        gc.callbacks.append(_on_gc)


def gc_time() -> float:
    """CPU time [s] the calling thread has spent in the garbage collector (since the hook
    was installed)."""
    return _collected.get(threading.get_ident(), 0.0)


def compute_time() -> float:
    """The calling thread's CPU time [s] without its garbage-collection pauses: the clock
    of deadlines that change behaviour (differences only are meaningful)."""
    return time.thread_time() - gc_time()


install()

__all__ = ["compute_time", "gc_time", "install"]
