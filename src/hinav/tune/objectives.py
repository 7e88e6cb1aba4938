"""What ``hinav tune`` optimises: one score, or several at once (a Pareto front).

Each objective is the mean over the trial's episodes of a per-episode value:

* ``time`` (minimise) — success-weighted time [s]: the episode's time when it reached the
  goal, else its time limit (``sim.max_time``), so a collision or a timeout costs as much
  as the slowest possible run and no failure can look fast;
* ``barn-score`` (maximise) — BARN's challenge score ``success * OT / clip(t, 2 OT, 8 OT)``
  [-] (suites that record ``barn_score``);
* ``success`` (maximise) — the share of episodes that reached the goal [-];
* ``iae`` (minimise) — ``iae_x + iae_y`` [m s], the tracking error integrated over the run
  (a failed run counts with what it drove: pair it with ``success``);
* ``clearance`` (maximise) — the smallest footprint-to-obstacle distance of the run [m].

An episode that could not run (status ``error``) fails its whole trial: the trial is kept
in the study as ``FAIL`` with the error, never dropped.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from hinav.errors import InputError

EpisodeValue = Callable[[str, Mapping[str, Any], float], "float | None"]
"""``(status, metrics, time limit [s]) -> value`` of one episode (``None``: no value)."""


@dataclass(frozen=True)
class Objective:
    """One optimised quantity.

    Attributes:
        name: Its ``--objective`` name.
        direction: ``minimize`` or ``maximize`` (Optuna's spelling).
        label: Axis and table label, with its unit.
        episode: The per-episode value.
        needs: A metric key the suite must record (``barn_score``), or ``None``.
    """

    name: str
    direction: Literal["minimize", "maximize"]
    label: str
    episode: EpisodeValue
    needs: str | None = None

    def value(self, episodes: Sequence[tuple[str, Mapping[str, Any], float]]) -> float:
        """The mean of the episodes' values (``nan`` when none has one)."""
        values = [v for s, m, t in episodes if (v := self.episode(s, m, t)) is not None]
        return float(np.mean(values)) if values else float("nan")

    def better(self, a: float, b: float) -> bool:
        """Whether ``a`` is strictly better than ``b``."""
        return a < b if self.direction == "minimize" else a > b


def _number(metrics: Mapping[str, Any], key: str) -> float | None:
    value = metrics.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if np.isfinite(value) else None


def _time(status: str, metrics: Mapping[str, Any], limit: float) -> float | None:
    t = _number(metrics, "time_s")
    return t if status == "succeeded" and t is not None else float(limit)


def _iae(status: str, metrics: Mapping[str, Any], limit: float) -> float | None:
    x, y = _number(metrics, "iae_x"), _number(metrics, "iae_y")
    return None if x is None or y is None else x + y


OBJECTIVES: dict[str, Objective] = {
    o.name: o
    for o in (
        Objective("time", "minimize", "success-weighted time [s]", _time),
        Objective(
            "barn-score",
            "maximize",
            "BARN score [-]",
            lambda s, m, t: _number(m, "barn_score"),
            needs="barn_score",
        ),
        Objective(
            "success", "maximize", "success rate [-]", lambda s, m, t: float(s == "succeeded")
        ),
        Objective("iae", "minimize", "IAE x + y [m s]", _iae),
        Objective(
            "clearance",
            "maximize",
            "min clearance [m]",
            lambda s, m, t: _number(m, "min_clearance_m"),
        ),
    )
}
"""The objectives by ``--objective`` name (module docstring)."""


def parse_objectives(text: str) -> list[Objective]:
    """The objectives of ``--objective``: one name, or several comma-separated.

    Raises:
        InputError: An unknown or repeated name, or none.
    """
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise InputError("name at least one objective", field="--objective")
    out = []
    for n in names:
        if n not in OBJECTIVES:
            raise InputError(
                f"unknown objective {n!r} (known: {', '.join(OBJECTIVES)})", field="--objective"
            )
        if OBJECTIVES[n] in out:
            raise InputError(f"{n!r} is given twice", field="--objective")
        out.append(OBJECTIVES[n])
    return out


def chosen_trial(
    objectives: Sequence[Objective], candidates: Sequence[tuple[int, Sequence[float]]]
) -> int:
    """The trial the study recommends: the best in the first objective among
    ``candidates`` (``(number, values)``: the best trial, or the Pareto front), ties broken
    by the next objectives, then by the lower trial number."""

    def key(item: tuple[int, Sequence[float]]) -> tuple[float, ...]:
        number, values = item
        signed = [
            v if o.direction == "minimize" else -v for o, v in zip(objectives, values, strict=True)
        ]
        return (*signed, float(number))

    return min(candidates, key=key)[0]


__all__ = ["OBJECTIVES", "EpisodeValue", "Objective", "chosen_trial", "parse_objectives"]
