"""Suite ``scene-1`` (§4.3.1, Fig. 19): pass between two obstacles, then bypass a third.

Standard and improved DWA (both with the adaptive MPC) on :class:`GapScene`. The suite's
own metric ``through_gap`` (:func:`through_gap`) says whether the robot passed between
the first two obstacles, as the paper's robot does; the report counts it per method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

from hinav._types import FloatArray
from hinav.bench.figures import Figure, paths_figure
from hinav.bench.store import Store
from hinav.bench.suite import SUITES, Suite, stack, trial_seed, world_rng
from hinav.bench.suites.paper_planning import PLANNING_METHODS
from hinav.bench.worlds import OBSTACLE_RADIUS
from hinav.bench.worlds import ROUND as _ROUND
from hinav.bench.worlds import base_spec as _base_spec
from hinav.bench.worlds import xy as _xy
from hinav.scenario.spec import Scenario

if TYPE_CHECKING:
    from hinav.sim.episode import EpisodeResult

NAME = "scene-1"
SCENE1 = NAME


@dataclass(frozen=True, kw_only=True)
class GapScene:
    """Scene I (§4.3.1): two obstacles with a passable gap, then a third one.

    A 12 m straight along +x from the origin. Obstacle A sits on the path, slightly to
    the left: ``(x_A, y_A)`` with ``x_A ~ 4 + U(-0.3, 0.3)``, ``y_A ~ U(0, 0.2)`` (so the
    robot must leave the path). Obstacle B is on the right at centre distance
    ``D ~ U(1.1, 1.3)`` m from A, shifted forward by ``U(0, 0.4)`` m: the gap between the
    discs is ``D - 0.4 = 0.7..0.9`` m, more than the robot's 0.3 m diameter plus two 0.1 m
    margins. Passing through the gap keeps the robot within ~0.5 m of the path; going
    round both discs on the right takes it to ~1.5 m, round A on the left to ~0.6 m.
    Obstacle C is further on, ``x_C = x_A + U(3.5, 4.5)``, ``y_C ~ U(-0.15, 0.15)``
    ("bypassing the last obstacle"). Every draw is made in this order.
    """

    name: str = "gap-scene"
    version: int = 1
    length: float = 12.0  # [m]

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def obstacles(self, trial: int, seed: int) -> FloatArray:
        """``(3, 2)`` centres [m] of A, B and C."""
        rng = world_rng(seed, trial, self.name)
        xa = 4.0 + float(rng.uniform(-0.3, 0.3))
        ya = float(rng.uniform(0.0, 0.2))
        dist = float(rng.uniform(1.1, 1.3))
        dx = float(rng.uniform(0.0, 0.4))
        xb = xa + dx
        yb = ya - math.sqrt(dist**2 - dx**2)
        xc = xa + float(rng.uniform(3.5, 4.5))
        yc = float(rng.uniform(-0.15, 0.15))
        return np.round(np.array([[xa, ya], [xb, yb], [xc, yc]]), _ROUND)

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        centers = self.obstacles(trial, seed)
        return _base_spec(
            name=f"scene-1-{trial}",
            description="Scene I: two obstacles with a passable gap, then a third.",
            path_points=[[0.0, 0.0], [self.length, 0.0]],
            corner_radius=0.0,
            bounds=(-1.0, -3.0, self.length + 1.0, 3.0),
            obstacles=[{"circle": {"center": _xy(c), "radius": OBSTACLE_RADIUS}} for c in centers],
            max_time=120.0,
            seed=trial_seed(seed, trial),
        )


def through_gap(scenario: Scenario, result: EpisodeResult) -> dict[str, Any]:
    """Scene I metric ``through_gap``: 1.0 when the driven path crosses the segment joining
    the centres of the first two obstacles (it passed between them), else 0.0."""
    a = np.asarray(scenario.world.circles[0].center, dtype=float)
    b = np.asarray(scenario.world.circles[1].center, dtype=float)
    xs = np.append(result.log["x"], result.final_pose[0])
    ys = np.append(result.log["y"], result.final_pose[1])
    p0 = np.column_stack([xs[:-1], ys[:-1]])
    p1 = np.column_stack([xs[1:], ys[1:]])

    def cross(o: FloatArray, p: FloatArray, q: FloatArray) -> FloatArray:
        return np.asarray(
            (p[..., 0] - o[..., 0]) * (q[..., 1] - o[..., 1])
            - (p[..., 1] - o[..., 1]) * (q[..., 0] - o[..., 0])
        )

    # Segments p0-p1 and a-b intersect when each one's ends lie on both sides of the other.
    straddle_ab = cross(a, b, p0) * cross(a, b, p1) <= 0.0
    straddle_p = cross(p0, p1, a) * cross(p0, p1, b) <= 0.0
    moving = np.any(p1 != p0, axis=1)
    crossed = bool(np.any(straddle_ab & straddle_p & moving))
    return {"through_gap": 1.0 if crossed else 0.0}


def scene1_text(summary: dict[str, Any]) -> list[str]:
    """How often each method passed between the two obstacles (the paper's robot does)."""
    lines = ["### Scene I (paper §4.3.1): through the gap", ""]
    for name, m in summary["methods"].items():
        stat = m["metrics"].get("through_gap")
        if stat is None or stat.get("mean") is None:
            lines.append(f"- `{name}`: no result.")
            continue
        k = round(stat["mean"] * stat["n"])
        lines.append(
            f"- `{name}` passed between the two obstacles in {k} of {stat['n']} completed trials."
        )
    prop = summary["methods"].get("improved-dwa+adaptive-mpc", {}).get("metrics", {})
    stat = prop.get("through_gap")
    if stat and stat.get("mean") is not None and stat["mean"] < 0.5:
        lines += [
            "",
            "Unlike the paper (where the robot passes between the two obstacles), our "
            "full stack mostly goes around them.",
        ]
    return lines


def fig19_scene1(store: Store, out: FsPath) -> Figure:
    """Fig. 19: scene I, passing between two obstacles and bypassing the third."""
    return paths_figure(
        store,
        out,
        key="fig19_scene1",
        title="Fig. 19 analogue: scene I",
        suite=SCENE1,
        methods=PLANNING_METHODS,
        local_paths=True,
    )


SUITES.register(NAME)(
    Suite(
        name=NAME,
        description="§4.3.1/Fig. 19: pass between two obstacles, then bypass a third",
        default_trials=5,
        methods=(stack("dwa", "adaptive-mpc"), stack("improved-dwa", "adaptive-mpc")),
        generator=GapScene(),
        metrics=(
            "success",
            "through_gap",
            "path_length_m",
            "mean_error_y_global",
            "max_lateral_error_global",
            "min_clearance_m",
        ),
        extra_metrics=through_gap,
        estimated_s=1.1,
        report=scene1_text,
        figures=(fig19_scene1,),
    )
)


__all__ = ["GapScene", "fig19_scene1", "scene1_text", "through_gap"]
