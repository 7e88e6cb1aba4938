"""Suite ``crossing``: people crossing a warehouse aisle back and forth at walking speeds.

Beyond the paper (issue 18). A 16 m straight aisle, 3.2 m wide between racks, with one to
three cross aisles (1.4 m gaps in both racks) at random places; in each, a person walks
from the side aisle on one side to the one on the other and back (``pingpong``, through
the robot's aisle) at ``U(0.3, 1.4)`` m/s, starting after ``U(0, 12)`` s, so the robot
meets them at any phase of their walk. People are pedestrians of the social force model
(``world.people``, :mod:`hinav.sim.crowd`) seen by the lidar as two legs; even trials'
people see the robot and keep away from it (*reactive*), odd trials' do not (*oblivious*:
the worst case, a person who never looks). The robot must wait for a gap and cross
behind a person (yielding, ``yield_s``), never run into one, and not stand in one's way.

A collision in which the robot stood still is counted apart (``struck_at_rest``): an
oblivious person faster than the robot can walk into a robot that has stopped.
Methods: the full stack and the improved DWA with the standard MPC.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hinav.bench.suite import SUITES, Suite, stack, trial_seed, world_rng
from hinav.bench.tables import fmt_rate, fmt_stat
from hinav.bench.tables import md_table as _table
from hinav.bench.worlds import PERSON_RADIUS
from hinav.bench.worlds import base_spec as _base_spec
from hinav.bench.worlds import rnd as _r
from hinav.scenario.spec import Scenario
from hinav.sim.episode import EpisodeResult
from hinav.sim.simulator import STRUCK_AT_REST

NAME = "crossing"
METRICS = (
    "success", "time_s", "yield_s", "min_clearance_m", "collided_moving", "struck_at_rest",
    "standstill_s",
)  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class CrossingAisle:
    """The crossing worlds; see the module docstring.

    Draws, in this order: the number of people ``{1, 2, 3}``; their cross aisles' x
    positions, ``U(3, 13)`` m at least 2.5 m apart (redrawn until they are); then per
    person the side it starts on, its speed and its start time.
    """

    name: str = "crossing-aisle"
    version: int = 1
    length: float = 16.0  # [m] the robot's route
    half_width: float = 1.6  # [m] the aisle's half width (racks' inner faces)
    rack: float = 1.0  # [m] rack depth
    gap: float = 1.4  # [m] width of a cross aisle
    side: float = 3.6  # [m] |y| of the side aisles the people walk between
    speeds: tuple[float, float] = (0.3, 1.4)  # [m/s]

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        rng = world_rng(seed, trial, self.name)
        n = int(rng.integers(1, 4))
        while True:
            xs = np.sort(rng.uniform(3.0, 13.0, size=n))
            if n == 1 or float(np.min(np.diff(xs))) >= 2.5:
                break
        reactive = trial % 2 == 0
        people = []
        for i, x in enumerate(xs.tolist()):
            sign = 1.0 if rng.uniform() < 0.5 else -1.0
            speed = float(rng.uniform(*self.speeds))
            t0 = float(rng.uniform(0.0, 12.0))
            people.append(
                {
                    "name": f"person{i}",
                    "goals": [[_r(x), _r(sign * self.side)], [_r(x), _r(-sign * self.side)]],
                    "speed": _r(speed),
                    "start_time": _r(t0),
                    "radius": PERSON_RADIUS,
                    "reactive": reactive,
                    "mode": "pingpong",
                    "body": "legs",
                }
            )
        spec = _base_spec(
            name=f"crossing-{trial}",
            description=f"{n} {'reactive' if reactive else 'oblivious'} people crossing an "
            "aisle back and forth through cross aisles.",
            path_points=[[0.0, 0.0], [self.length, 0.0]],
            corner_radius=0.0,
            bounds=(-1.5, -self.side - 0.9, self.length + 1.5, self.side + 0.9),
            obstacles=self._racks(xs),
            max_time=240.0,
            seed=trial_seed(seed, trial),
        )
        spec["world"]["people"] = people
        return spec

    def _racks(self, xs: np.ndarray) -> list[dict[str, Any]]:
        """Boxes of both racks, cut where the cross aisles are."""
        x0, x1 = -1.5, self.length + 1.5
        cuts = [x0]
        for x in xs.tolist():
            cuts += [x - 0.5 * self.gap, x + 0.5 * self.gap]
        cuts.append(x1)
        boxes = []
        y = self.half_width + 0.5 * self.rack
        for a, b in zip(cuts[::2], cuts[1::2], strict=True):
            if b - a < 1e-6:
                continue
            for s in (1.0, -1.0):
                centre = [_r(0.5 * (a + b)), _r(s * y)]
                boxes.append({"box": {"center": centre, "size": [_r(b - a), self.rack]}})
        return boxes


CROSSING = CrossingAisle()


def crossing_metrics(scenario: Scenario, result: EpisodeResult) -> dict[str, Any]:
    """Whether the people were oblivious, and how a collision happened."""
    people = scenario.spec.world.people
    oblivious = bool(people) and not any(p.reactive for p in people)
    collided = result.status == "collided"
    at_rest = collided and result.metrics.get("collision_reason") == STRUCK_AT_REST
    return {
        "oblivious": 1.0 if oblivious else 0.0,
        "people": float(len(people)),
        "struck_at_rest": 1.0 if at_rest else 0.0,
        "collided_moving": 1.0 if collided and not at_rest else 0.0,
    }


def report(summary: dict[str, Any]) -> list[str]:
    """The crossing suite's table (:func:`people_table`) with its targets."""
    return people_table(
        summary,
        "People crossing a 3.2 m aisle back and forth through cross aisles, 1-3 people at "
        "0.3-1.4 m/s, reactive (even trials) and oblivious (odd trials). Targets for the "
        "full stack: success >= 95 %, no collision while moving, struck at rest < 1 %.",
    )


def people_table(summary: dict[str, Any], intro: str) -> list[str]:
    """Success, both kinds of collision, yielding and duration per method, after
    ``intro``."""
    rows = []
    for name, m in summary["methods"].items():
        counts = m.get("status_counts", {})
        mm = m["metrics"]
        other = {k: v for k, v in counts.items() if k not in ("succeeded", "collided")}
        rows.append(
            [
                name,
                fmt_rate(m.get("success_rate")),
                fmt_stat(mm.get("collided_moving")),
                fmt_stat(mm.get("struck_at_rest")),
                ", ".join(f"{k} {v}" for k, v in sorted(other.items())) or "–",
                fmt_stat(mm.get("yield_s")),
                fmt_stat(m["metrics_successful"].get("time_s")),
                fmt_stat(mm.get("min_clearance_m")),
            ]
        )
    header = [
        "method", "success", "collided moving (share)", "struck at rest (share)",
        "other endings", "yield_s", "time_s (successful)", "min_clearance_m",
    ]  # fmt: skip
    return [intro, "", *_table(header, rows)]


SUITES.register(NAME)(
    Suite(
        name=NAME,
        description="People crossing an aisle back and forth at walking speeds, reactive and "
        "oblivious; success, collisions while moving or at rest, yield_s",
        default_trials=20,
        methods=(stack("improved-dwa", "adaptive-mpc"), stack("improved-dwa", "mpc")),
        generator=CROSSING,
        metrics=METRICS,
        extra_metrics=crossing_metrics,
        estimated_s=10.0,
        report=report,
    )
)


__all__ = ["CROSSING", "CrossingAisle", "crossing_metrics", "people_table", "report"]
