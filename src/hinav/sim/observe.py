"""Watching an episode as it runs: per-cycle observers and real-time pacing.

:func:`~hinav.sim.episode.run_episode` hands every control cycle, once it is logged, to
its observers (a live viewer, a pacer) as a :class:`CycleFrame`. Observers only look: they
get the cycle's records as the loop holds them and must not change them, so an episode
with observers logs exactly what it logs without them. Whatever an observer does with
the wall clock (:class:`RealTimePacer` sleeps) happens between cycles, outside the
navigator's timed stages; only a wall-clock search budget (``planner.search_deadline``,
off by default) makes an episode depend on the wall clock at all.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.nav.navigator import CycleResult
from hinav.scenario.spec import Scenario

CATCH_UP_LIMIT = 0.25
"""[s] of wall-clock lag behind the paced schedule after which the pacer gives up on
catching up (it would otherwise send the missed cycles as one burst) and starts anew."""


@dataclass(frozen=True)
class CycleFrame:
    """One control cycle as an observer sees it (read only).

    Attributes:
        row: The cycle's log row (``t`` [s], ``x``, ``y`` [m], ``yaw`` [rad], ``v`` [m/s],
            ``omega`` [rad/s], ``cmd_v``, ``cmd_omega``, ``person<i>_x``, ...: see
            :mod:`hinav.sim.episode`): the robot's true state.
        observation: What the stack was given this cycle (its scan, its pose estimate).
        cycle: The navigator's answer: command, reference, mode, the tracker's output
            (prediction, horizons) and the planner's trace when an observer asked for it.
        new_local_path: The reference is a local path first handed over this cycle.
    """

    row: Mapping[str, float | int | str]
    observation: Observation
    cycle: CycleResult
    new_local_path: bool

    @property
    def time(self) -> float:
        """The cycle's simulation time [s]."""
        return self.observation.time


class CycleObserver(Protocol):
    """Something that watches an episode cycle by cycle (:func:`run_episode`'s observers).

    Attributes:
        wants_trace: Ask the planner for its decision trace every cycle (the sub-goal
            candidates, the planner state); the episode keeps the trace only if ``trace``.
    """

    wants_trace: bool

    def on_start(self, scenario: Scenario, global_path: Path) -> None:
        """The episode is about to run its first cycle on ``global_path``."""

    def on_cycle(self, frame: CycleFrame) -> None:
        """A cycle was logged (before the simulator steps on to the next one)."""


class RealTimePacer:
    """Holds the episode to ``speed`` times real time: cycle ``k`` is let through no
    earlier than ``(t_k - t_0) / speed`` [s] of wall time after the first.

    Args:
        speed: Simulated seconds per wall-clock second (> 0; 1: real time).
        clock: The wall clock [s] (monotonic).
        sleep: Sleeps for a duration [s].
    """

    wants_trace = False

    def __init__(
        self,
        speed: float = 1.0,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not speed > 0.0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self.speed = float(speed)
        self._clock = clock
        self._sleep = sleep
        self._origin: tuple[float, float] | None = None  # (simulation time, wall time) [s]

    def on_start(self, scenario: Scenario, global_path: Path) -> None:
        self._origin = None

    def on_cycle(self, frame: CycleFrame) -> None:
        now = self._clock()
        if self._origin is None:
            self._origin = (frame.time, now)
            return
        t0, w0 = self._origin
        wait = w0 + (frame.time - t0) / self.speed - now
        if wait > 0.0:
            self._sleep(wait)
        elif wait < -CATCH_UP_LIMIT:  # fell behind (slow cycles): pace on from here
            self._origin = (frame.time, now)


__all__ = ["CATCH_UP_LIMIT", "CycleFrame", "CycleObserver", "RealTimePacer"]
