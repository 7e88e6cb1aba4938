"""Suite ``smoke``: a 6 m straight with one obstacle beside it, for tests and a quick check.

Two tracking-only stacks (``none+pid`` at the default and at a lower speed) on
:class:`SmokeWorld`; no paper section, the report draws the driven paths.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hinav.bench.suite import SUITES, Method, Suite, stack, trial_seed, world_rng
from hinav.bench.worlds import OBSTACLE_RADIUS
from hinav.bench.worlds import base_spec as _base_spec
from hinav.bench.worlds import rnd as _r

NAME = "smoke"


@dataclass(frozen=True, kw_only=True)
class SmokeWorld:
    """A 6 m straight with one disc beside it: ``x ~ 3 + U(-0.5, 0.5)``, ``|y| ~ U(0.6, 0.8)``
    on a random side (so even the no-planning stack passes it)."""

    name: str = "smoke"
    version: int = 1

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        rng = world_rng(seed, trial, self.name)
        x = 3.0 + float(rng.uniform(-0.5, 0.5))
        y = float(rng.uniform(0.6, 0.8)) * float(rng.choice(np.array([-1.0, 1.0])))
        return _base_spec(
            name=f"smoke-{trial}",
            description="Smoke test: a 6 m straight with one obstacle beside it.",
            path_points=[[0.0, 0.0], [6.0, 0.0]],
            corner_radius=0.0,
            bounds=(-1.0, -2.0, 7.0, 2.0),
            obstacles=[{"circle": {"center": [_r(x), _r(y)], "radius": OBSTACLE_RADIUS}}],
            max_time=60.0,
            seed=trial_seed(seed, trial),
        )


SUITES.register(NAME)(
    Suite(
        name=NAME,
        description="Quick check: a 6 m straight with one obstacle beside it (a few seconds)",
        default_trials=3,
        methods=(
            stack("none", "pid"),
            Method(
                name="none+pid-slow",
                planner="none",
                controller="pid",
                planner_params={"speed": 0.2},
            ),
        ),
        generator=SmokeWorld(),
        metrics=("success", "path_length_m", "time_s", "iae_x", "iae_y", "min_clearance_m"),
        estimated_s=0.3,
    )
)


__all__ = ["SmokeWorld"]
