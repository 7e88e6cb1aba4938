"""Resumable searches: planning work that can be spread over several control cycles.

A search is a generator that yields before each unit of work (one DWA evaluation) and
returns its result (``Search[T] = Generator[None, None, T]``): resuming it does one unit
of work (the first resumption only its set-up). Searches compose with
``yield from``: the planning layer's replan (sub-goal candidates, each a local-path
generation, then the via-point detour) is one search made of the DWA's
:meth:`~hinav.planning.dwa.DWAPlanner.path_search` searches.

:func:`run_search` runs one to its end (the paper's behaviour: the whole replan in one
cycle). :class:`BudgetedSearch` runs one a bounded amount per cycle and picks it up again
in the next, so no cycle blocks for several control periods:

* a work budget (``evaluations`` per cycle) is deterministic: the same scenario and seed
  give the same log, whatever the machine's speed (the default in simulation);
* a time budget (``deadline``, a :func:`time.perf_counter` instant) stops the cycle's work
  when the wall clock passes it, as on a real robot; the log then depends on the machine.

Between the cycles the search's inputs (the pose, the obstacles it was started with) stay
as they were when it started: the result is exactly what the search would have returned
in one go.
"""

from __future__ import annotations

import time
from collections.abc import Generator
from typing import Generic, TypeVar

T = TypeVar("T")

Search = Generator[None, None, T]
"""A resumable search: yields after each unit of work, returns its result."""


_EXPIRY_STEPS = 1000
"""Resumptions an expired search may take to return (each without work: it is a bug if
it needs more)."""


def run_search(search: Search[T]) -> T:
    """Run ``search`` to its end and return its result."""
    while True:
        try:
            next(search)
        except StopIteration as done:
            return done.value  # type: ignore[no-any-return]


class SearchControl:
    """What a running search reads at each resumption: whether it must answer now.

    Attributes:
        expired: The search ran out of cycles: it must return its best answer so far
            without further units of work (a local-path generation returns the path
            driven so far, a replan skips the candidates not tried yet).
    """

    def __init__(self) -> None:
        self.expired = False


class BudgetedSearch(Generic[T]):
    """A search run a bounded amount of work per control cycle.

    Args:
        search: The search; it reads ``control`` at each resumption.
        control: The search's :class:`SearchControl`.
        max_cycles: Cycles after which the search must answer with its best so far
            (``None``: no limit).

    Attributes:
        work: Units of work done so far.
        cycles: Cycles in which :meth:`advance` ran.
        done: Whether the search has returned.
        result: Its result once ``done``.
    """

    def __init__(
        self,
        search: Search[T],
        control: SearchControl | None = None,
        max_cycles: int | None = None,
    ) -> None:
        self._search = search
        self.control = control if control is not None else SearchControl()
        self.max_cycles = max_cycles
        self.work = 0
        self.cycles = 0
        self.done = False
        self.result: T | None = None
        self._started = False

    def advance(self, budget: int | None = None, deadline: float | None = None) -> bool:
        """Work until the search returns, ``budget`` units are done this cycle, or the
        wall clock passes ``deadline`` (checked after each unit, so at least one unit is
        done per call). Returns :attr:`done`.

        Args:
            budget: Units of work this cycle (``None``: unbounded).
            deadline: A :func:`time.perf_counter` instant [s], or ``None``.
        """
        if self.done:
            return True
        self.cycles += 1
        spent = 0
        try:
            if not self._started:  # the set-up, up to before the first unit
                self._started = True
                next(self._search)
            while budget is None or spent < budget:
                spent += 1  # one unit, up to before the next one (or the end)
                self.work += 1
                next(self._search)
                if deadline is not None and time.perf_counter() >= deadline:
                    break
            if self.max_cycles is not None and self.cycles >= self.max_cycles:
                self.control.expired = True  # answer now with the best so far
                for _ in range(_EXPIRY_STEPS):
                    next(self._search)
                raise RuntimeError("a search went on working after it expired")
        except StopIteration as finished:
            self.result = finished.value
            self.done = True
        return self.done

    def cancel(self) -> None:
        """Drop the search (its reason went away)."""
        self._search.close()
        self.done = True


__all__ = ["BudgetedSearch", "Search", "SearchControl", "run_search"]
