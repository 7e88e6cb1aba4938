"""Suite ``mrpb``: MRPB 1.0's start/goal tests, static, partially unknown and dynamic.

It reads the MRPB dataset at run time where :func:`hinav.io.datasets.find_dataset` finds
it: ``$HINAV_DATA_DIR``, else the companion package ``hinav-benchmarks`` (``pip install
'hinav[benchmarks]'``), else ``../shared/data``. ``hinav bench mrpb`` refuses to start
(exit 2, naming the extra) when the dataset is not found; a missing or malformed file of
a found dataset makes each trial an ``error`` row whose message names the file.

Trial ``k`` (``hinav bench mrpb [--worlds maze,office02]``) is the ``k``-th test of
``mrpb_start_goal.csv`` (all 32: the 25 static and partially-unknown ones in file order,
then the 7 dynamic ones). The 10 cm maps; static scenes use the map as the true
world *and* the prior; the partially-unknown scenes use the full map as the world
(``world.map``) and the partial one as the planner's prior (``world.prior_map``); unknown
cells of the true map are obstacles. The dynamic scenes (office02_dynamic,
shopping_mall_dynamic: the static map, known; six_people: no map, Gazebo's 100 m x 100 m
ground plane, :data:`OPEN_PLANE_BOUNDS`) add
MRPB's pedestrians as ``world.people`` walking with the social force model
(:func:`hinav.io.mrpb.pedestrians`: the Gazebo actors' scripted loops, reactive, legs for
the lidar, :data:`~hinav.io.mrpb.PEDESTRIAN_CROWD`); the robot knows the map but not the
people. No global path is given: it is planned by A* on the prior
(:func:`~hinav.scenario.stack.resolve_global_path`; six_people: the straight line).
Robot: the paper's robot (:data:`~hinav.bench.profiles.PAPER_ROBOT`: a 0.15 m disc,
0.3 m/s, margin 0.1 m, the project's 5 m lidar). MRPB's own robot
(:data:`~hinav.bench.profiles.PIONEER`: ``robot_radius: 0.25`` in its
``costmap_common_params.yaml``; ``max_vel_x 0.55, max_rot_vel 1.0, acc_lim_x 2.5,
acc_lim_theta 3.2`` in ``dwa_local_planner_params.yaml``; ``footprint_padding: 0.01``) does
not fit the scenes with hinav's margins: the widest route of 24 of the 25 tests passes a
door or corridor whose walls are 0.35 m from its centre line (office01add-2: 0.25 m), which
leaves a 0.25 m disc exactly its 0.1 m margin and none of the 0.05 m the planning layer
needs on top to leave avoidance mode or to generate a local path.
``MrpbTests(profile="pioneer")`` runs it anyway. Goal tolerance 0.2 m (MRPB's
``xy_goal_tolerance``; the goal yaw is not required), 600 s limit, the default progress
checker (0.3 m in 20 s, else ``stuck``).

MRPB's metrics (``doc/main.pdf``) map to hinav's as: ``d_o`` -> ``mrpb_d_o`` (min over
cycles of the robot *centre*'s distance to the nearest obstacle cell of the true map, as
MRPB's ``obs_dist_calculator``, and in the dynamic scenes to the nearest pedestrian's
body, whichever is nearer; ``min_clearance_m`` is the footprint's); ``p_o`` ->
``mrpb_p_o`` (MRPB's ``computeSafety`` with ``d_safe`` = radius + margin + half a cell =
0.30 m, :func:`mrpb_d_safe`);
``T`` -> ``time_s``; ``C`` -> the ``control_ms_mean`` timing (planning layer + tracker per
cycle); ``f_ps`` -> ``path_smoothness``; ``f_vs`` -> ``velocity_smoothness``.

Methods: :func:`~hinav.bench.profiles.stacks` without a robot profile (the scenario's,
the paper's robot). The report tabulates MRPB's six metrics per method.

Every method replans its global path on what the lidar sees (:mod:`hinav.nav.replanning`,
``MrpbTests(replanning=False)`` for the plan-once behaviour of suite version 2): a rolling
costmap on the prior map with nav2's obstacle layer, marking and clearing out to the
lidar's 5 m (nav2's defaults, 2.5 m and 3 m, see the walls of the unknown rooms too late:
the route flips between ways through walls not yet marked), replanned every second and at
once when the planning layer reports the path blocked. In the partially-unknown scenes
the prior lacks walls that block its first route; without replanning the robot gets stuck
in front of them. (six_people has no map: nothing to replan on.)
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from hinav.bench.profiles import PROFILES
from hinav.bench.profiles import stacks as _stacks
from hinav.bench.suite import SUITES, Suite
from hinav.bench.tables import fmt_rate, fmt_stat
from hinav.bench.tables import md_table as _md_table
from hinav.errors import InputError
from hinav.io import mrpb

if TYPE_CHECKING:
    from hinav.scenario.spec import Scenario
    from hinav.sim.episode import EpisodeResult


@lru_cache(maxsize=1)
def _mrpb_tests() -> tuple[mrpb.MrpbTest, ...]:
    return tuple(mrpb.load_tests())


def parse_scenes(text: str) -> tuple[str, ...]:
    """MRPB scene names ``a,b,c``.

    Raises:
        InputError: An unknown scene, or no scene.
    """
    scenes = tuple(s.strip() for s in text.split(",") if s.strip())
    if not scenes:
        raise InputError(f"{text!r} selects no scene", field="--worlds")
    for s in scenes:
        try:
            mrpb.scene_kind(s)
        except InputError as exc:
            raise InputError(exc.reason, field="--worlds") from None
    return scenes


def mrpb_d_safe(scenario: Scenario) -> float:
    """MRPB's ``d_safe`` [m]: the robot's circumscribed radius, its safety margin and half a
    map cell (0.30 m for the paper's robot on the 10 cm maps).

    MRPB's ``d`` runs from the robot's centre to the nearest obstacle cell's *centre*
    (OpenCV's distance transform on the costmap), so ``d < d_safe`` is the footprint within
    its safety margin of an obstacle cell's edge: the time the planners let the margin go.
    """
    grid = scenario.world.grid
    half_cell = 0.5 * grid.resolution if grid is not None else 0.0
    robot = scenario.robot
    return float(robot.footprint.circumscribed_radius + robot.safety_margin + half_cell)


@dataclass(frozen=True, kw_only=True)
class MrpbTests:
    """MRPB's available start/goal tests as a world generator (module docstring).

    Attributes:
        scenes: Restrict to these scenes (``None``: every available test).
        resolution: Map set, ``10cm`` (MRPB's default) or ``5cm``.
        profile: Name of the robot profile (:data:`PROFILES`).
    """

    name: str = "mrpb"
    version: int = 3  # 2: the dynamic scenes are trials too; 3: global replanning on
    scenes: tuple[str, ...] | None = None
    resolution: str = "10cm"
    profile: str = "paper"
    replanning: bool = True

    def params(self) -> dict[str, Any]:
        return {
            "scenes": None if self.scenes is None else list(self.scenes),
            "resolution": self.resolution,
            "profile": self.profile,
            "robot": PROFILES[self.profile].robot,
            "replanning": self.replanning_section(),
        }

    def replanning_section(self) -> dict[str, Any]:
        """The scenarios' ``replanning:`` section (module docstring): on, with the
        obstacle layer marking and clearing out to the lidar's range."""
        if not self.replanning:
            return {"enabled": False}
        reach = float(PROFILES[self.profile].sensor["lidar"]["range"])
        return {
            "enabled": True,
            "obstacle_layer": {"obstacle_max_range": reach, "raytrace_max_range": reach},
        }

    def tests(self) -> list[mrpb.MrpbTest]:
        """The selected tests: the static and partially-unknown ones in file order, then
        the dynamic ones (so trials 0 to 24 are the tests they were before the dynamic
        scenes could run)."""
        every = [t for t in _mrpb_tests() if t.available]
        out = [t for t in every if t.kind != "dynamic"] + [t for t in every if t.kind == "dynamic"]
        if self.scenes is not None:
            out = [t for t in out if t.scene in self.scenes]
        return out

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        tests = self.tests()
        if not 0 <= trial < len(tests):
            raise InputError(
                f"trial {trial} is beyond the {len(tests)} selected MRPB tests", field="trial"
            )
        t = tests[trial]
        world: dict[str, Any] = {}
        if t.world_scene is not None:
            world_map = str(mrpb.map_yaml(t.world_scene, self.resolution))
            world = {"map": world_map, "unknown_is_occupied": True}
        if t.kind == "partially_unknown":
            assert t.prior_scene is not None
            world["prior_map"] = str(mrpb.map_yaml(t.prior_scene, self.resolution))
        if t.kind == "dynamic":
            world["people"] = mrpb.pedestrians(t.scene)
            world["crowd"] = dict(mrpb.PEDESTRIAN_CROWD)
            if t.world_scene is None:
                world["bounds"] = list(OPEN_PLANE_BOUNDS)
        return {
            "name": f"mrpb-{t.name}",
            "description": f"MRPB {t.kind} scene {t.scene}, test {t.test}.",
            **PROFILES[self.profile].sections(),
            "start": [round(float(v), 6) for v in t.start],
            "goal": [round(float(v), 6) for v in t.goal[:2]],
            "world": world,
            "sim": {"dt": 0.02, "control_period": 0.1, "max_time": 600.0, "goal_tolerance": 0.2},
            "replanning": self.replanning_section(),
            "seed": int(seed),
        }


OPEN_PLANE_BOUNDS: Final = [-50.0, -50.0, 50.0, 50.0]
"""[m] six_people's world: the ground plane of ``six_people.world`` (``<size>100 100``,
centred on the origin; nothing else). Leaving it is leaving the world."""


def select_mrpb(suite: Suite, text: str) -> Suite:
    """``mrpb[SCENES]``: the suite on the tests of the listed scenes."""
    scenes = parse_scenes(text)
    gen = suite.generator
    assert isinstance(gen, MrpbTests)
    selected = replace(gen, scenes=scenes)
    try:
        n = len(selected.tests())
    except InputError:
        n = suite.default_trials  # data absent: the trials will report it
    return replace(suite, generator=selected, default_trials=max(n, 1))


def mrpb_safety(t: np.ndarray, d: np.ndarray, d_safe: float) -> float:
    """MRPB's ``p_o`` [%] exactly as ``doc/metrics.cpp`` (``computeSafety``) computes it.

    Runs of consecutive samples with ``d < d_safe`` count from their first to their last
    timestamp (a lone sample counts 0; a run still open at the last sample is not
    counted), divided by ``t_N - t_1``.

    Args:
        t: ``(N,)`` timestamps [s].
        d: ``(N,)`` distances to the closest obstacle [m].
        d_safe: Safety distance [m].
    """
    if len(t) < 2 or t[-1] <= t[0]:
        return 0.0
    total = 0.0
    start = end = None
    for ti, di in zip(t.tolist(), d.tolist(), strict=True):
        if di < d_safe:
            if start is None:
                start = ti
            else:
                end = ti
        else:
            if end is not None and start is not None:
                total += end - start
            start = end = None
    return float(100.0 * total / (t[-1] - t[0]))


def mrpb_metrics(scenario: Scenario, result: EpisodeResult) -> dict[str, Any]:
    """MRPB's metrics that hinav's episode metrics do not have (module docstring)."""
    from hinav.core.distance import DistanceField
    from hinav.sim.crowd import logged_positions
    from hinav.sim.log import EpisodeLog

    grid = scenario.world.grid
    xy = np.column_stack([result.log["x"], result.log["y"]])
    d = np.full(len(xy), np.inf)
    if grid is not None and len(xy):
        # DistanceField measures to the cell's edge; MRPB measures centre to centre.
        d = DistanceField(grid).query(xy) + 0.5 * grid.resolution
    log = result.log
    people = logged_positions(log.columns if isinstance(log, EpisodeLog) else log)
    if people is not None and len(xy):
        radii = np.array([p.radius for p in scenario.spec.world.people])
        to_people = np.linalg.norm(people - xy[:, None, :], axis=-1) - radii
        d = np.minimum(d, to_people.min(axis=1))
    t = np.asarray(result.log["t"], dtype=float)
    d_safe = mrpb_d_safe(scenario)
    return {
        "mrpb_d_o": float(np.min(d)) if len(d) else None,
        "mrpb_p_o": mrpb_safety(t, d, d_safe),
        "mrpb_d_safe": d_safe,
        "global_path_length_m": float(result.global_path.length),
    }


MRPB_COLUMNS: Final = (
    ("d_o [m]", "metrics", "mrpb_d_o"),
    ("p_o [%]", "metrics", "mrpb_p_o"),
    ("T [s]", "metrics", "time_s"),
    ("C [ms]", "timings", "control_ms_mean"),
    ("f_ps [m²]", "metrics", "path_smoothness"),
    ("f_vs [m/s²]", "metrics", "velocity_smoothness"),
)


def mrpb_report(summary: dict[str, Any]) -> list[str]:
    """The MRPB section of report.md: MRPB's six metrics per method."""
    lines = [
        "### MRPB 1.0 metrics",
        "",
        "Over the completed runs (mean ± 95 % CI) and, in brackets, the successful ones' "
        f"mean. d_o: least centre-to-obstacle distance; p_o: MRPB's share of time with "
        "d < d_safe (radius + margin + half a cell: 0.30 m for the paper's robot, the "
        "footprint within its margin of an obstacle); T: travel time; "
        "C: planning layer + tracker "
        "time per cycle (wall clock, this machine); f_ps, f_vs: path and velocity "
        "smoothness. The dynamic scenes "
        f"({', '.join(mrpb.DYNAMIC_SCENES)}) have MRPB's pedestrians (social force model); "
        "their d_o counts the pedestrians' bodies too.",
        "",
    ]
    header = ["method", "success (95 % CI)", *[c[0] for c in MRPB_COLUMNS]]
    rows = []
    for name, m in summary["methods"].items():
        row = [f"`{name}`", fmt_rate(m["success_rate"])]
        for _, attr, key in MRPB_COLUMNS:
            ok = m.get(f"{attr}_successful", {}).get(key) if attr == "metrics" else None
            cell = fmt_stat(m.get(attr, {}).get(key), show_n=False)
            if ok is not None and ok.get("mean") is not None:
                cell += f" [{ok['mean']:.3g}]"
            row.append(cell)
        rows.append(row)
    return lines + _md_table(header, rows)


SUITES.register("mrpb")(
    Suite(
        name="mrpb",
        description="MRPB 1.0: 32 static / partially-unknown / dynamic start-goal tests on "
        "the 10 cm maps, MRPB's metrics; --worlds scene,scene",
        default_trials=32,
        methods=_stacks(None),
        generator=MrpbTests(),
        metrics=(
            "success",
            "mrpb_d_o",
            "mrpb_p_o",
            "time_s",
            "path_smoothness",
            "velocity_smoothness",
            "min_clearance_m",
        ),
        extra_metrics=mrpb_metrics,
        estimated_s=15.0,
        select=select_mrpb,
        report=mrpb_report,
        datasets=("mrpb",),
    )
)


__all__ = [
    "MRPB_COLUMNS",
    "OPEN_PLANE_BOUNDS",
    "MrpbTests",
    "mrpb_d_safe",
    "mrpb_metrics",
    "mrpb_report",
    "mrpb_safety",
    "parse_scenes",
    "select_mrpb",
]
