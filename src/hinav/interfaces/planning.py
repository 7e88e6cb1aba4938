"""The planning layer's vocabulary at its boundaries: the kind of reference it hands the
tracker, the status of a generated local path and the rule a sub-goal came from.

Each is a :class:`~enum.StrEnum` whose values are the strings the log, the decision trace
and the JSON files have always carried, so a member compares equal to its old string and
converts to it with ``str()`` (done only at the edges: log columns, JSON).
"""

from __future__ import annotations

from enum import StrEnum


class ReferenceKind(StrEnum):
    """Which path a :class:`~hinav.interfaces.types.Reference` carries."""

    GLOBAL = "global"  # the global path (nominal mode)
    LOCAL = "local"  # a local path of the planning layer (avoidance mode)


class LocalPathStatus(StrEnum):
    """How the generation of a local path towards a sub-goal ended."""

    REACHED = "reached"  # the sub-goal was reached
    BLOCKED = "blocked"  # no admissible velocity at rest
    STALLED = "stalled"  # no progress, or circling
    TIMEOUT = "timeout"  # the time or length limit


class SubgoalRule(StrEnum):
    """Which rule produced a sub-goal selector's candidates (SPEC section 2)."""

    FIXED = "fixed"  # the fixed-interval baseline
    NEXT_SUBPATH = "next_subpath"  # Gamma is the next sub-path (eq. 13, d_curr >= tau_path)
    CURRENT_SUBPATH = "current_subpath"  # Gamma is the current sub-path (eq. 13)
    BEYOND_OBSTACLE = "beyond_obstacle"  # one sub-path length beyond the blocked stretch
    DEFERRED = "deferred"  # nothing feasible yet and the obstacle far: no sub-goal
