"""The tuning / held-back split of a suite's worlds: the study sees only the tuning part,
the report judges its best parameters on the held-back part.

* A suite with its own rule (:attr:`~hinav.bench.suite.Suite.split`; BARN: the
  challenge's 50 test worlds are held back) is split by it; ``--tune-worlds N`` and
  ``--held-back-worlds M`` then take ``N`` (``M``) of each part's worlds, evenly spaced
  over it.
* Any other suite draws its worlds from a seeded generator: the tuning worlds are trials
  ``0 .. N-1`` under the study's seed, the held-back worlds trials ``0 .. M-1`` under
  :func:`held_back_seed` of it, so the two sets are independent draws. A suite whose
  worlds do not depend on the seed (a fixed scene) is held back on the same worlds with
  other random streams only, and the report says so.

The parts are renamed ``SUITE/tune`` and ``SUITE/held-back`` in the results store.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hinav.bench.suite import Suite
from hinav.errors import InputError

HELD_BACK_KEY = 0x48454C44  # "HELD"
"""Spawn key of the held-back seed (:func:`held_back_seed`)."""


def held_back_seed(seed: int) -> int:
    """The base seed of the held-back worlds of a study with ``seed``: an independent
    stream (``SeedSequence(seed, spawn_key=(HELD_BACK_KEY,))``), in ``[0, 2**63)``."""
    ss = np.random.SeedSequence(entropy=int(seed), spawn_key=(HELD_BACK_KEY,))
    return int(ss.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class Part:
    """One side of the split.

    Attributes:
        suite: The suite (renamed ``SUITE/tune`` or ``SUITE/held-back``).
        trials: The trial indices run.
        seed: The base seed they are run with.
    """

    suite: Suite
    trials: tuple[int, ...]
    seed: int


@dataclass(frozen=True)
class Split:
    """The two parts and a note on how they were made (for the report)."""

    tune: Part
    held_back: Part
    note: str


def _spaced(n_available: int, n: int | None, option: str) -> tuple[int, ...]:
    if n is None or n >= n_available:
        if n is not None and n > n_available:
            raise InputError(f"the part has only {n_available} worlds, not {n}", field=option)
        return tuple(range(n_available))
    picks = np.unique(np.round(np.linspace(0, n_available - 1, n)).astype(int))
    return tuple(int(i) for i in picks)


def _seed_free(suite: Suite, seed: int, other: int) -> bool:
    """Whether the suite's first world is the same under both seeds (seed fields aside)."""
    a, b = suite.spec(0, seed), suite.spec(0, other)
    strip = ("seed", "name")
    return {k: v for k, v in a.items() if k not in strip} == {
        k: v for k, v in b.items() if k not in strip
    }


def split_suite(
    suite: Suite, seed: int, *, tune_worlds: int | None, held_back_worlds: int | None
) -> Split:
    """The split of ``suite`` for a study with base seed ``seed`` (module docstring).

    Args:
        suite: The suite (a selection already applied, ``barn[0:300:2]``).
        seed: The study's base seed.
        tune_worlds: Worlds to tune on (default: all of a split suite's tuning part, else
            the suite's default trials).
        held_back_worlds: Worlds held back (same defaults).

    Raises:
        InputError: More worlds asked than a part has, or the suite's rule leaves a part
            empty.
    """
    if suite.split is not None:
        tune, held = suite.split(suite)
        t_trials = _spaced(tune.default_trials, tune_worlds, "--tune-worlds")
        h_trials = _spaced(held.default_trials, held_back_worlds, "--held-back-worlds")
        return Split(
            Part(replace(tune, name=f"{suite.name}/tune"), t_trials, seed),
            Part(replace(held, name=f"{suite.name}/held-back"), h_trials, seed),
            f"the suite's own split (BARN holds back the challenge's 50 test worlds): "
            f"{len(t_trials)} of its {tune.default_trials} tuning worlds and "
            f"{len(h_trials)} of its {held.default_trials} held-back worlds, evenly spread",
        )
    other = held_back_seed(seed)
    n_tune = tune_worlds or suite.default_trials
    n_held = held_back_worlds or suite.default_trials
    note = (
        f"tuning worlds: trials 0..{n_tune - 1} under seed {seed}; held-back worlds: trials "
        f"0..{n_held - 1} under seed {other}, independent draws of the suite's generator"
    )
    if _seed_free(suite, seed, other):
        note = (
            "this suite's worlds do not depend on the seed: the held-back episodes are the "
            f"same worlds with other random streams (seed {other}), not unseen worlds"
        )
    return Split(
        Part(replace(suite, name=f"{suite.name}/tune"), tuple(range(n_tune)), seed),
        Part(replace(suite, name=f"{suite.name}/held-back"), tuple(range(n_held)), other),
        note,
    )


__all__ = ["HELD_BACK_KEY", "Part", "Split", "held_back_seed", "split_suite"]
