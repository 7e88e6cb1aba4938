"""Contracts of the control layer that the layers above it read (the navigator, safety)."""

from __future__ import annotations

from enum import StrEnum


class SolveStatus(StrEnum):
    """Outcome of one MPC cycle; the value is the readable name used in logs.

    Every value a tracker's ``info["solver_status"]`` can carry is a member: the outcomes of
    a solve, and :attr:`SKIPPED` for a cycle in which no solve was attempted (the tracker
    was told to stop and ramps down instead, or turns in place to the path's heading).
    """

    SUCCESS = "success"
    MAX_ITER = "max_iter"
    INFEASIBLE = "infeasible"
    DEADLINE = "deadline"
    NONFINITE = "nonfinite"
    ERROR = "error"
    SKIPPED = "skipped"

    @property
    def ok(self) -> bool:
        """Whether the solution may be applied."""
        return self is SolveStatus.SUCCESS

    @property
    def failed(self) -> bool:
        """Whether a solve was attempted and failed (neither :attr:`SUCCESS` nor skipped)."""
        return self not in _NOT_FAILED

    @classmethod
    def parse(cls, value: object) -> SolveStatus | None:
        """The member a logged ``solver_status`` value names, ``None`` for anything else
        (a tracker without a solver logs none)."""
        try:
            return cls(value) if isinstance(value, str) else None
        except ValueError:
            return None

    @classmethod
    def failures(cls) -> frozenset[SolveStatus]:
        """The statuses that count as a failed solve (those whose :attr:`failed` is true)."""
        return frozenset(s for s in cls if s.failed)


_NOT_FAILED = frozenset({SolveStatus.SUCCESS, SolveStatus.SKIPPED})
