"""Suites ``scene-2-walking`` and ``aisle-walking``: the paper's Scene II and the default
``aisle`` with their person at real walking speeds (issue 18).

The paper's person walks at 0.25-0.4 m/s, slower than most people; these variants draw
the person's speed from ``U(1.0, 1.4)`` m/s (and, on ``aisle``, its start time from
``U(0, 10)`` s, so the robot meets it at any phase), everything else as in the original.
The person is still the scenario's ``moving`` obstacle: it walks its waypoints whatever
the robot does (oblivious). Methods: as in Scene II (``dwa+pid`` and the full stack) and,
on ``aisle``, the full stack and the improved DWA with the standard MPC.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml

from hinav.bench.suite import SUITES, Suite, stack, trial_seed, world_rng
from hinav.bench.suites.crossing import crossing_metrics, people_table
from hinav.bench.suites.scene_2 import PersonScene
from hinav.bench.worlds import rnd as _r
from hinav.scenario.spec import builtin_path

WALKING = (1.0, 1.4)
"""[m/s] Real walking speeds."""


@dataclass(frozen=True, kw_only=True)
class WalkingPersonScene(PersonScene):
    """Scene II (:class:`PersonScene`) with the person at ``speeds`` [m/s]."""

    name: str = "person-scene-walking"
    speeds: tuple[float, float] = WALKING

    def speed_range(self) -> tuple[float, float]:
        return self.speeds


@dataclass(frozen=True, kw_only=True)
class WalkingAisle:
    """The built-in ``aisle`` scenario with its person at ``speeds`` [m/s], starting after
    ``U(0, 10)`` s (drawn in this order)."""

    name: str = "aisle-walking"
    version: int = 1
    speeds: tuple[float, float] = WALKING

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        rng = world_rng(seed, trial, self.name)
        speed = float(rng.uniform(*self.speeds))
        t0 = float(rng.uniform(0.0, 10.0))
        spec: dict[str, Any] = yaml.safe_load(builtin_path("aisle").read_text())
        spec["name"] = f"aisle-walking-{trial}"
        spec["seed"] = trial_seed(seed, trial)
        for obstacle in spec["world"]["obstacles"]:
            moving = obstacle.get("moving")
            if moving is not None:
                moving["speed"] = _r(speed)
                moving["start_time"] = _r(t0)
        return spec


def _scene2_report(summary: dict[str, Any]) -> list[str]:
    return people_table(
        summary, "Scene II (paper §4.3.2) with the person at 1.0-1.4 m/s (oblivious)."
    )


def _aisle_report(summary: dict[str, Any]) -> list[str]:
    return people_table(
        summary, "The default aisle with its person at 1.0-1.4 m/s (oblivious), any phase."
    )


SUITES.register("scene-2-walking")(
    Suite(
        name="scene-2-walking",
        description="Scene II (§4.3.2) with the person at real walking speeds, 1.0-1.4 m/s",
        default_trials=10,
        methods=(stack("dwa", "pid"), stack("improved-dwa", "adaptive-mpc")),
        generator=WalkingPersonScene(),
        metrics=("success", "time_s", "yield_s", "min_clearance_m", "mean_error_y"),
        extra_metrics=crossing_metrics,
        estimated_s=2.0,
        report=_scene2_report,
    )
)

SUITES.register("aisle-walking")(
    Suite(
        name="aisle-walking",
        description="The default aisle scenario with its person at real walking speeds, "
        "1.0-1.4 m/s, starting at a random time",
        default_trials=10,
        methods=(stack("improved-dwa", "adaptive-mpc"), stack("improved-dwa", "mpc")),
        generator=WalkingAisle(),
        metrics=("success", "time_s", "yield_s", "min_clearance_m", "standstill_s"),
        extra_metrics=crossing_metrics,
        estimated_s=8.0,
        report=_aisle_report,
    )
)


__all__ = ["WALKING", "WalkingAisle", "WalkingPersonScene"]
