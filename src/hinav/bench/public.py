"""The public benchmarks' old import path: BARN and MRPB now live in their own suite modules.

:mod:`hinav.bench.suites.barn`, :mod:`hinav.bench.suites.mrpb` and the robot profiles of
:mod:`hinav.bench.profiles`; this module re-exports their public names.
"""

from __future__ import annotations

from hinav.bench.profiles import JACKAL, PAPER_ROBOT, PIONEER, PROFILES, RobotProfile
from hinav.bench.suites.barn import (
    BARN_BOUNDS,
    BarnWorlds,
    barn_metrics,
    barn_report,
    parse_worlds,
    select_barn,
)
from hinav.bench.suites.mrpb import (
    MrpbTests,
    mrpb_metrics,
    mrpb_report,
    mrpb_safety,
    parse_scenes,
    select_mrpb,
)

__all__ = [
    "BARN_BOUNDS",
    "JACKAL",
    "PAPER_ROBOT",
    "PIONEER",
    "PROFILES",
    "BarnWorlds",
    "MrpbTests",
    "RobotProfile",
    "barn_metrics",
    "barn_report",
    "mrpb_metrics",
    "mrpb_report",
    "mrpb_safety",
    "parse_scenes",
    "parse_worlds",
    "select_barn",
    "select_mrpb",
]
