"""Suite ``scene-2`` (§4.3.2, Figs. 21–22): a person walking back and forth across the path.

``dwa+pid`` against the full stack on :class:`PersonScene`. The report puts the mean
tracking errors beside the paper's and judges the reductions it quotes for the full stack.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

from hinav.bench.figures import Figure, paths_figure, series_figure
from hinav.bench.store import Store
from hinav.bench.suite import SUITES, Suite, stack, trial_seed, world_rng
from hinav.bench.tables import Comparison, compare, fmt_stat
from hinav.bench.tables import md_table as _table
from hinav.bench.tables import mean_of as _mean
from hinav.bench.tables import missing_note as _missing
from hinav.bench.tables import num as _num
from hinav.bench.tables import pct_change as _pct_change
from hinav.bench.worlds import PERSON_RADIUS
from hinav.bench.worlds import base_spec as _base_spec
from hinav.bench.worlds import rnd as _r

NAME = "scene-2"
SCENE2 = NAME
SCENE2_METHODS = ("dwa+pid", "improved-dwa+adaptive-mpc")

# The paper's numbers (Wang et al. 2025, §4.3.2).
PAPER_SCENE2 = {
    "dwa+pid": {"mean_error_x": 0.113, "mean_error_y": 0.109},
    "improved-dwa+adaptive-mpc": {"mean_error_x": 0.011, "mean_error_y": 0.017},
}
PAPER_SCENE2_CHANGE_PCT = {"mean_error_x": -90.26, "mean_error_y": -84.40}


@dataclass(frozen=True, kw_only=True)
class PersonScene:
    """Scene II (§4.3.2): a person walking back and forth along and across the path.

    A 16 m straight along +x from the origin, no static obstacles. The person is a disc
    of radius 0.25 m walking ``pingpong`` over three waypoints that zig-zag across the
    path: ``(x0, y1), (x0 + 3, -y2), (x0 + 6, y3)`` with ``x0 ~ 5 + U(-0.5, 0.5)`` and
    ``y1, y2, y3 ~ U(0.6, 1.0)``, at ``U(0.25, 0.4)`` m/s, starting after ``U(0, 5)`` s; so
    the robot meets it walking towards it and walking its way, and crossing the path.
    Draws are made in this order.
    """

    name: str = "person-scene"
    version: int = 1
    length: float = 16.0  # [m]

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def speed_range(self) -> tuple[float, float]:
        """The person's walking speeds [m/s]: the paper's scene, U(0.25, 0.4)."""
        return (0.25, 0.4)

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        rng = world_rng(seed, trial, self.name)
        x0 = 5.0 + float(rng.uniform(-0.5, 0.5))
        ys = rng.uniform(0.6, 1.0, size=3)
        speed = float(rng.uniform(*self.speed_range()))
        t0 = float(rng.uniform(0.0, 5.0))
        waypoints = [[_r(x0), _r(ys[0])], [_r(x0 + 3.0), _r(-ys[1])], [_r(x0 + 6.0), _r(ys[2])]]
        person = {
            "moving": {
                "name": "person",
                "circle": {"radius": PERSON_RADIUS},
                "waypoints": waypoints,
                "speed": _r(speed),
                "mode": "pingpong",
                "start_time": _r(t0),
            }
        }
        return _base_spec(
            name=f"scene-2-{trial}",
            description="Scene II: a person walking back and forth across the path.",
            path_points=[[0.0, 0.0], [self.length, 0.0]],
            corner_radius=0.0,
            bounds=(-1.0, -3.0, self.length + 1.0, 3.0),
            obstacles=[person],
            max_time=150.0,
            seed=trial_seed(seed, trial),
        )


def scene2_table(summary: dict[str, Any]) -> list[str]:
    """The mean tracking errors, ours beside the paper's, and their changes."""
    methods = summary["methods"]
    header = [
        "",
        "dwa+pid (ours)",
        "baseline (paper)",
        "full stack (ours)",
        "proposed (paper)",
        "change (ours)",
        "change (paper)",
    ]
    rows = []
    for key in ("mean_error_x", "mean_error_y", "mean_error_x_global", "mean_error_y_global"):
        a = methods.get("dwa+pid", {}).get("metrics", {}).get(key)
        b = methods.get("improved-dwa+adaptive-mpc", {}).get("metrics", {}).get(key)
        ch = _pct_change(b.get("mean") if b else None, a.get("mean") if a else None)
        paper = PAPER_SCENE2_CHANGE_PCT.get(key)
        rows.append(
            [
                f"{key} [m]",
                fmt_stat(a),
                _num(PAPER_SCENE2["dwa+pid"].get(key)),
                fmt_stat(b),
                _num(PAPER_SCENE2["improved-dwa+adaptive-mpc"].get(key)),
                "–" if ch is None else f"{ch:+.1f} %",
                "–" if paper is None else f"{paper:+.2f} %",
            ]
        )
    lines = ["### Scene II (paper §4.3.2): mean tracking error", ""]
    lines += _table(header, rows)
    lines += [
        "",
        "`mean_error_*`: against the path the tracker follows (the paper's tracking "
        "error); `*_global`: against the global path (no paper number).",
    ]
    return lines


def comparisons(summary: dict[str, Any]) -> list[Comparison]:
    """The mean tracking error reductions the paper quotes for the full stack."""
    suite = NAME
    out: list[Comparison] = []
    base, prop = "dwa+pid", "improved-dwa+adaptive-mpc"
    for key, p in PAPER_SCENE2_CHANGE_PCT.items():
        ch = _pct_change(_mean(summary, prop, key), _mean(summary, base, key))
        axis = key[-1]
        out.append(
            compare(
                suite,
                f"scene II mean tracking error {axis} change, full stack vs dwa+pid",
                ch,
                p,
                "%",
                _missing(summary, (prop, base)),
            )
        )
    return out


def fig21_scene2(store: Store, out: FsPath) -> Figure:
    """Fig. 21: scene II, the robot and the walking person at six instants."""
    return paths_figure(
        store,
        out,
        key="fig21_scene2",
        title="Fig. 21 analogue: scene II",
        suite=SCENE2,
        methods=SCENE2_METHODS,
        moving_snapshots=True,
    )


def fig22_scene2_error(store: Store, out: FsPath) -> Figure:
    """Fig. 22: scene II tracking error in x and y over time."""
    return series_figure(
        store,
        out,
        key="fig22_scene2_error",
        title="Fig. 22 analogue: scene II tracking error",
        suite=SCENE2,
        methods=SCENE2_METHODS,
        columns=(("err_x", "error x [m]"), ("err_y", "error y [m]")),
    )


SUITES.register(NAME)(
    Suite(
        name=NAME,
        description="§4.3.2/Fig. 22: a person walking back and forth across the path",
        default_trials=5,
        methods=(stack("dwa", "pid"), stack("improved-dwa", "adaptive-mpc")),
        generator=PersonScene(),
        metrics=(
            "success",
            "mean_error_x",
            "mean_error_y",
            "mean_error_x_global",
            "mean_error_y_global",
            "min_clearance_m",
        ),
        estimated_s=1.6,
        report=scene2_table,
        comparisons=comparisons,
        figures=(fig21_scene2, fig22_scene2_error),
    )
)


__all__ = [
    "PAPER_SCENE2",
    "PAPER_SCENE2_CHANGE_PCT",
    "SCENE2_METHODS",
    "PersonScene",
    "comparisons",
    "fig21_scene2",
    "fig22_scene2_error",
    "scene2_table",
]
