"""The soak suite's old import path: it now lives in :mod:`hinav.bench.suites.soak`.

This module re-exports its public names and :func:`~hinav.bench.suite.require_safety`.
"""

from __future__ import annotations

from hinav.bench.suite import require_safety
from hinav.bench.suites.soak import (
    FAULT_GROUPS,
    SOAK,
    SOAK_ROUTE,
    SoakWorld,
    random_faults,
    soak_metrics,
)

__all__ = [
    "FAULT_GROUPS",
    "SOAK",
    "SOAK_ROUTE",
    "SoakWorld",
    "random_faults",
    "require_safety",
    "soak_metrics",
]
