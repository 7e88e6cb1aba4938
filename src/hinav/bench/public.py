"""Public benchmarks as hinav suites: BARN (``barn``) and MRPB 1.0 (``mrpb``).

Both read the shared data folder at run time (:func:`hinav.io.barn.shared_data_dir`,
``$HINAV_DATA_DIR`` or ``../shared/data``); hinav ships none of it. A missing or malformed
dataset file makes each trial an ``error`` row whose message names the file.

**BARN** (``hinav bench barn [--worlds 0:300:6]``, or ``barn[0:300:6]``): trial ``k`` is
world ``worlds[k]`` of the 300 static worlds (default: all, in order). The world is

* every cylinder of ``cylinders_i.npy`` (containment walls included) as a circle obstacle
  of radius 0.075 m, exactly where Gazebo has it;
* no prior map (``map_known: false``): the robot knows the cylinders only through its lidar;
* the global path: start, the centres of the organisers' A* path cells (cell ``(r, c)`` at
  ``(-4.425 + 0.15 r, 5.175 + 0.15 c)`` m, the same cell->world mapping as the grid's, see
  :mod:`hinav.io.barn`), goal; so the robot is given the organisers' A* route through
  free space (never re-planned). The cells the A* path walks along the entry column
  before turning into the field (and along the exit column) are left out
  (:attr:`~hinav.io.barn.BarnWorld.global_path_points`): they fold the path back on
  itself at an acute angle;
* start ``(-2.25, 3, pi/2)``, goal ``(-2.25, 13)``, success within 1 m of the goal before
  100 s, a collision ends the episode; the progress checker is off (its window is the time
  limit), so a robot that stalls runs out the 100 s like in the challenge;
* bounds ``x in [-6, 1.5]``, ``y in [-0.6, 15]``: the containment box (walls x = -4.425,
  -0.075, y = 0.075) and the field are inside, and beyond y ~ 9.6, where the walls end,
  the open ground has 1.5 m either side of the field and 2 m past the goal.

Each run is scored with the challenge metric under both clips (:func:`barn_metrics`):
``barn_score = success * OT / clip(t, 2 OT, 8 OT)`` and ``barn_score_4ot`` (``4 OT``),
OT = reference path length / 2 m/s exactly as run.py computes it (= ``barn_index.csv``).

Methods: a robot profile (the method's ``scenario`` sections: robot and sensor) x a stack:

* ``jackal/...``: the Clearpath Jackal of the challenge: footprint 0.42 x 0.33 m
  (BARN's costmap ``footprint +/-0.21, +/-0.165``), safety margin 0.1 m (its
  ``footprint_padding``); limits of the organisers' DWA (``TrajectoryPlannerROS`` in
  ``base_local_planner_params.yaml``): 0.5 m/s, 1.57 rad/s, 10 m/s^2, 20 rad/s^2. (The
  Jackal's own controller limits, ``jackal_control/config/control.yaml``, are 2.0 m/s,
  4.0 rad/s, 20 m/s^2, 25 rad/s^2; at those speeds the paper's stack, tuned for 0.3 m/s,
  cuts corners into cylinders, so the comparison with the organisers' DWA is made at their
  speed.) Lidar: the Hokuyo UST-10 of ``jackal_description`` in Gazebo: 720 beams over
  270 degrees, 0.1-30 m.
* ``paper/...``: the paper's robot (§4.1, Table 1): a 0.15 m disc, 0.3 m/s, 1 rad/s, the
  project's 5 m, 360-beam, full-circle lidar (:data:`~hinav.bench.suites.SENSOR_SPEC`).

Stacks: ``improved-dwa+adaptive-mpc`` (the full stack), ``dwa+adaptive-mpc`` (standard
DWA, fixed sub-goals) and ``none+dwa-direct`` (the DWA's best ``(v, omega)`` drives the
robot along the global path: the closest analogue of the organisers' move_base DWA, with
its ``sim_time`` 2 s and 6 x 20 samples). The Jackal's two hierarchical stacks use 2 cm
instead of 5 cm for the avoidance-exit hysteresis and the local paths' extra margin
(:data:`JACKAL_LAYER_PARAMS` says why); everything else is the stacks' defaults.

**MRPB** (``hinav bench mrpb [--worlds maze,office02]``): trial ``k`` is the ``k``-th
available test of ``mrpb_start_goal.csv`` (25 of 32; the 7 tests of the three dynamic
scenes are not available: their pedestrians move only as Gazebo plugins). The 10 cm maps;
static scenes use the map as the true world *and* the prior; the partially-unknown scenes
use the full map as the world (``world.map``) and the partial one as the planner's prior
(``world.prior_map``); unknown cells of the true map are obstacles. No global path is
given: it is planned by A* on the prior (:func:`~hinav.scenario.stack.resolve_global_path`).
Robot: the paper's robot (:data:`PAPER_ROBOT`: a 0.15 m disc, 0.3 m/s, margin 0.1 m, the
project's 5 m lidar). MRPB's own robot (:data:`PIONEER`: ``robot_radius: 0.25`` in its
``costmap_common_params.yaml``; ``max_vel_x 0.55, max_rot_vel 1.0, acc_lim_x 2.5,
acc_lim_theta 3.2`` in ``dwa_local_planner_params.yaml``; ``footprint_padding: 0.01``) does
not fit the scenes with hinav's margins: the widest route of 24 of the 25 tests passes a
door or corridor whose walls are 0.35 m from its centre line (office01add-2: 0.25 m), which
leaves a 0.25 m disc exactly its 0.1 m margin and none of the 0.05 m the planning layer
needs on top to leave avoidance mode or to generate a local path; in a full run with it
nearly every episode ended ``stuck`` in the first door. ``MrpbTests(profile="pioneer")``
runs it anyway. Goal tolerance 0.2 m (MRPB's ``xy_goal_tolerance``; the goal yaw is not
required), 600 s limit, the default progress checker (0.3 m in 20 s, else ``stuck``).

MRPB's metrics (``doc/main.pdf``) map to hinav's as: ``d_o`` -> ``mrpb_d_o`` (min over
cycles of the robot *centre*'s distance to the nearest obstacle cell of the true map, as
MRPB's ``obs_dist_calculator``; ``min_clearance_m`` is the footprint's); ``p_o`` ->
``mrpb_p_o`` (MRPB's ``computeSafety`` with ``d_safe`` = radius + margin + half a cell =
0.30 m, :func:`mrpb_d_safe`);
``T`` -> ``time_s``; ``C`` -> the ``control_ms_mean`` timing (planning layer + tracker per
cycle); ``f_ps`` -> ``path_smoothness``; ``f_vs`` -> ``velocity_smoothness``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from hinav.bench.suites import SENSOR_SPEC, SUITES, Method, Suite
from hinav.errors import InputError
from hinav.io import barn, mrpb

if TYPE_CHECKING:
    from hinav.scenario.spec import Scenario
    from hinav.sim.episode import EpisodeResult

_ROUND: Final = 4  # decimals [m] of generated coordinates


# ============================================================================ profiles


@dataclass(frozen=True)
class RobotProfile:
    """A robot and its sensor, as scenario sections (``robot:``, ``sensor:``).

    Attributes:
        name: Prefix of the method names (``jackal``).
        robot: The ``robot:`` section.
        sensor: The ``sensor:`` section.
    """

    name: str
    robot: dict[str, Any]
    sensor: dict[str, Any]

    def sections(self) -> dict[str, Any]:
        return {"robot": dict(self.robot), "sensor": dict(self.sensor)}


JACKAL: Final = RobotProfile(
    name="jackal",
    robot={
        "model": "unicycle",
        "footprint": [[0.21, 0.165], [-0.21, 0.165], [-0.21, -0.165], [0.21, -0.165]],
        "safety_margin": 0.1,  # [m] BARN costmap footprint_padding
        "max_speed": 0.5,  # [m/s] organisers' DWA max_vel_x (Jackal hardware: 2.0)
        "max_yaw_rate": 1.57,  # [rad/s] max_vel_theta (hardware: 4.0)
        "max_accel": 10.0,  # [m/s^2] acc_lim_x (hardware: 20)
        "max_yaw_accel": 20.0,  # [rad/s^2] acc_lim_theta (hardware: 25)
    },
    sensor={
        "lidar": {
            "range": 30.0,  # [m] jackal_description hokuyo_ust10 max_range
            "min_range": 0.1,  # [m]
            "beams": 720,  # samples
            "fov": round(1.5 * math.pi, 6),  # [rad] -2.35619 .. 2.35619
            "noise_std": 0.0,
        }
    },
)
"""The Clearpath Jackal of the BARN challenge (module docstring)."""

PAPER_ROBOT: Final = RobotProfile(
    name="paper",
    robot={
        "model": "unicycle",
        "radius": 0.15,
        "safety_margin": 0.1,
        "max_speed": 0.3,
        "max_yaw_rate": 1.0,
        "max_accel": 0.5,
        "max_yaw_accel": 2.0,
    },
    sensor=dict(SENSOR_SPEC),
)
"""The paper's robot (§4.1, Table 1) with the project's lidar."""

PIONEER: Final = RobotProfile(
    name="pioneer",
    robot={
        "model": "unicycle",
        "radius": 0.25,  # [m] MRPB costmap robot_radius
        "safety_margin": 0.1,
        "max_speed": 0.55,  # [m/s] MRPB DWA max_vel_x
        "max_yaw_rate": 1.0,  # [rad/s] max_rot_vel
        "max_accel": 2.5,  # [m/s^2] acc_lim_x
        "max_yaw_accel": 3.2,  # [rad/s^2] acc_lim_theta
    },
    sensor=dict(SENSOR_SPEC),
)
"""The Pioneer-like robot of MRPB's configuration (module docstring)."""

DWA_DIRECT_PARAMS: Final = {"dwa": {"predict_time": 2.0, "v_samples": 6, "w_samples": 20}}
"""dwa-direct as move_base's TrajectoryPlannerROS in BARN: sim_time 2 s, 6 x 20 samples."""


JACKAL_LAYER_PARAMS: Final = {"exit_margin": 0.02, "dwa": {"generator": {"extra_margin": 0.02}}}
"""Planning-layer parameters of the Jackal methods (defaults 0.05 and 0.05).

BARN's A* paths keep 0.29-0.375 m from the cylinder surfaces (BARN's C-space: the 5 x 5
cells around every path cell are free). The least clearance of the Jackal's covering
circles (two of radius 0.196 m) along the path is then 0.094-0.20 m over the 300 worlds
(median 0.152 m): about its 0.1 m margin, but in 141 worlds less than the margin plus the
hysteresis band (``exit_margin``) needed to leave avoidance mode, and less than the margin
plus the ``extra_margin`` that DWA local paths must keep. Once in avoidance there (a
cylinder seen close, a phantom moving track), the layer could neither return to the global
path nor generate a local path, and stood still until the time limit (worlds 80, 114, 181,
220, 271, 278 of a full run with the defaults). 2 cm bands fit the Jackal into BARN's
passages with its full 0.1 m margin.
"""


def _stacks(
    profile: RobotProfile | None, layer: dict[str, Any] | None = None
) -> tuple[Method, ...]:
    """The three compared stacks, with ``profile``'s robot and sensor (if given) and the
    planning-layer parameters ``layer`` for the two hierarchical stacks."""
    prefix = f"{profile.name}/" if profile is not None else ""
    sections = profile.sections() if profile is not None else {}
    params = dict(layer or {})
    return (
        Method(
            name=f"{prefix}improved-dwa+adaptive-mpc",
            planner="improved-dwa",
            controller="adaptive-mpc",
            planner_params=params,
            scenario=sections,
        ),
        Method(
            name=f"{prefix}dwa+adaptive-mpc",
            planner="dwa",
            controller="adaptive-mpc",
            planner_params=params,
            scenario=sections,
        ),
        Method(
            name=f"{prefix}none+dwa-direct",
            planner="none",
            controller="dwa-direct",
            controller_params=DWA_DIRECT_PARAMS,
            scenario=sections,
        ),
    )


# ============================================================================ BARN

BARN_BOUNDS: Final = (-6.0, -0.6, 1.5, 15.0)
"""World bounds [m] (module docstring)."""


def parse_worlds(text: str, n: int = barn.N_WORLDS) -> tuple[int, ...]:
    """World indices from ``start:stop[:step]`` (a slice of 0..n-1, bounds within 0..n,
    step >= 1) or ``i,j,k``.

    Raises:
        InputError: Malformed text, an index outside ``0..n-1``, a repeat, or no world.
    """
    t = text.strip()
    try:
        if ":" in t:
            parts = [int(p) if p.strip() else None for p in t.split(":")]
            if len(parts) > 3 or (len(parts) == 3 and parts[2] is not None and parts[2] < 1):
                raise ValueError
            for bound in parts[:2]:
                if bound is not None and not 0 <= bound <= n:
                    raise InputError(f"world {bound} is not in 0..{n}", field="--worlds")
            worlds = list(range(n))[slice(*parts)]
        else:
            worlds = [int(p) for p in t.split(",") if p.strip()]
    except ValueError:
        raise InputError(
            f"worlds must be start:stop[:step] or a list i,j,k, got {text!r}", field="--worlds"
        ) from None
    bad = [w for w in worlds if not 0 <= w < n]
    if bad:
        raise InputError(f"world {bad[0]} is not in 0..{n - 1}", field="--worlds")
    if len(set(worlds)) != len(worlds):
        raise InputError(f"a world is repeated in {text!r}", field="--worlds")
    if not worlds:
        raise InputError(f"{text!r} selects no world", field="--worlds")
    return tuple(worlds)


@lru_cache(maxsize=8)
def _barn_world(index: int) -> barn.BarnWorld:
    return barn.load_world(index)


@dataclass(frozen=True, kw_only=True)
class BarnWorlds:
    """The BARN worlds as a world generator (the module docstring has the mapping).

    The data is read from :func:`~hinav.io.barn.shared_data_dir` in the process that
    builds the world.

    Attributes:
        worlds: The world index of each trial.
    """

    name: str = "barn"
    version: int = 1
    worlds: tuple[int, ...] = tuple(range(barn.N_WORLDS))

    def params(self) -> dict[str, Any]:
        return {"worlds": list(self.worlds), "bounds": list(BARN_BOUNDS)}

    def world(self, trial: int) -> int:
        """The world index of ``trial``."""
        if not 0 <= trial < len(self.worlds):
            raise InputError(
                f"trial {trial} is beyond the {len(self.worlds)} selected worlds", field="trial"
            )
        return self.worlds[trial]

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        i = self.world(trial)
        w = _barn_world(i)
        obstacles = [
            {"circle": {"center": [round(float(x), _ROUND), round(float(y), _ROUND)],
                        "radius": barn.CYLINDER_RADIUS}}
            for x, y in w.cylinders
        ]  # fmt: skip
        return {
            "name": f"barn-{i}",
            "description": f"BARN world {i}: {len(w.cylinders)} cylinders, no prior map.",
            **PAPER_ROBOT.sections(),
            "start": [round(v, 6) for v in barn.START],
            "goal": list(barn.GOAL),
            "global_path": {"points": np.round(w.global_path_points, _ROUND).tolist()},
            "world": {"bounds": list(BARN_BOUNDS), "map_known": False, "obstacles": obstacles},
            "sim": {
                "dt": 0.02,
                "control_period": 0.1,
                "max_time": barn.TIME_LIMIT,
                "goal_tolerance": barn.GOAL_TOLERANCE,
                "progress": {"distance": 0.3, "time": barn.TIME_LIMIT},
            },
            "seed": int(seed),
        }


def select_barn(suite: Suite, text: str) -> Suite:
    """``barn[SEL]``: the suite on the worlds :func:`parse_worlds` reads from ``SEL``."""
    worlds = parse_worlds(text)
    gen = suite.generator
    assert isinstance(gen, BarnWorlds)
    return replace(suite, generator=replace(gen, worlds=worlds), default_trials=len(worlds))


def _world_of(scenario: Scenario) -> int:
    return int(scenario.name.rsplit("-", 1)[1])


@lru_cache(maxsize=1)
def _dwa_worlds() -> frozenset[int]:
    try:
        return frozenset(r.world for r in barn.load_dwa_log())
    except InputError:
        return frozenset(range(0, barn.N_WORLDS, 6))  # the log's 50 test worlds


def barn_metrics(scenario: Scenario, result: EpisodeResult) -> dict[str, Any]:
    """BARN's per-run metrics: the world, OT, both scores and the outcome flags.

    ``test50_*`` are set only on the 50 worlds of the organisers' DWA log (0, 6, ..., 294),
    so their means compare with that log world for world.
    """
    i = _world_of(scenario)
    ot = _barn_world(i).optimal_time
    ok = result.success
    t = float(result.metrics["time_s"])
    out: dict[str, Any] = {
        "world": i,
        "optimal_time_s": ot,
        "barn_score": barn.challenge_score(ok, t, ot, barn.CLIP_CURRENT),
        "barn_score_4ot": barn.challenge_score(ok, t, ot, barn.CLIP_OLD),
        "barn_collision": 1.0 if result.status == "collided" else 0.0,
        "barn_timeout": 1.0 if result.status in ("timeout", "stuck") else 0.0,
        "time_over_ot": t / ot,
    }
    if i in _dwa_worlds():
        out.update(
            test50_success=1.0 if ok else 0.0,
            test50_score=out["barn_score"],
            test50_score_4ot=out["barn_score_4ot"],
        )
    return out


PUBLISHED_DWA: Final = {"success": (0.85, 0.88), "score_4ot": (0.158, 0.169)}
"""The organisers' DWA in Gazebo, 50 test worlds x 10 runs (published range)."""


def _stat(m: dict[str, Any], key: str) -> float | None:
    s = m.get("metrics", {}).get(key)
    return None if s is None else s.get("mean")


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


def _num3(x: float | None) -> str:
    return "–" if x is None else f"{x:.3f}"


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def barn_report(summary: dict[str, Any]) -> list[str]:
    """The BARN section of report.md: per method success, collision, timeout and mean
    scores, beside the organisers' DWA (published, and computed from their log)."""
    from hinav.bench.report import fmt_rate

    lines = [
        "### BARN: success and challenge score",
        "",
        "**Ours is a kinematic simulation** (exact cylinders, ideal drive response, a "
        "noiseless lidar, no localisation error), which is easier than the organisers' "
        "Gazebo runs: compare with care. Score = success x OT / clip(t, k OT, 8 OT), "
        "OT = reference path length / 2 m/s; mean over the runs (one run per world and "
        "method). `test50`: the 50 worlds of the organisers' DWA log (0, 6, ..., 294).",
        "",
    ]
    header = [
        "method",
        "runs",
        "success (95 % CI)",
        "collision",
        "timeout",
        "score (2·OT clip)",
        "score (4·OT clip)",
        "test50 success",
        "test50 score (2·OT)",
        "test50 score (4·OT)",
        "mean t / OT",
    ]
    rows = []
    for name, m in summary["methods"].items():
        rows.append(
            [
                f"`{name}`",
                str(m["completed"]),
                fmt_rate(m["success_rate"]),
                _pct(_stat(m, "barn_collision")),
                _pct(_stat(m, "barn_timeout")),
                _num3(_stat(m, "barn_score")),
                _num3(_stat(m, "barn_score_4ot")),
                _pct(_stat(m, "test50_success")),
                _num3(_stat(m, "test50_score")),
                _num3(_stat(m, "test50_score_4ot")),
                "–" if _stat(m, "time_over_ot") is None else f"{_stat(m, 'time_over_ot'):.2f}",
            ]
        )
    lo, hi = PUBLISHED_DWA["success"]
    slo, shi = PUBLISHED_DWA["score_4ot"]
    rows.append(
        [
            "organisers' DWA, published (Gazebo)",
            "500",
            f"{100 * lo:.0f}–{100 * hi:.0f} %",
            "–",
            "–",
            "–",
            f"{slo:.3f}–{shi:.3f}",
            "(same)",
            "–",
            "(same)",
            "–",
        ]
    )
    try:
        dwa = barn.summarize_dwa_log(barn.load_dwa_log(), barn.load_index())
    except InputError as exc:
        note = f"The organisers' DWA log could not be read ({exc})."
    else:
        rows.append(
            [
                "organisers' DWA, from `res_dwa_out.txt` (Gazebo)",
                f"{dwa['runs']:.0f}",
                _pct(dwa["success"]),
                _pct(dwa["collision"]),
                _pct(dwa["timeout"]),
                _num3(dwa["score"]),
                _num3(dwa["score_4ot"]),
                _pct(dwa["success"]),
                _num3(dwa["score"]),
                _num3(dwa["score_4ot"]),
                "–",
            ]
        )
        note = (
            "The log row is computed here from the organisers' 500 runs (50 test worlds x 10) "
            "with OT from `barn_index.csv` (run.py's start); its last column is the run time "
            "over OT, not a score."
        )
    lines += _md_table(header, rows)
    lines += ["", note]
    return lines


# ============================================================================ MRPB


@lru_cache(maxsize=1)
def _mrpb_tests() -> tuple[mrpb.MrpbTest, ...]:
    return tuple(mrpb.load_tests())


def parse_scenes(text: str) -> tuple[str, ...]:
    """MRPB scene names ``a,b,c`` (static or partially unknown).

    Raises:
        InputError: An unknown or dynamic scene, or no scene.
    """
    scenes = tuple(s.strip() for s in text.split(",") if s.strip())
    if not scenes:
        raise InputError(f"{text!r} selects no scene", field="--worlds")
    for s in scenes:
        try:
            kind = mrpb.scene_kind(s)
        except InputError as exc:
            raise InputError(exc.reason, field="--worlds") from None
        if kind == "dynamic":
            raise InputError(
                f"MRPB scene {s!r} is dynamic: not available (Gazebo-only pedestrians)",
                field="--worlds",
            )
    return scenes


PROFILES: Final = {p.name: p for p in (JACKAL, PAPER_ROBOT, PIONEER)}
"""The robot profiles by name."""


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
    version: int = 1
    scenes: tuple[str, ...] | None = None
    resolution: str = "10cm"
    profile: str = "paper"

    def params(self) -> dict[str, Any]:
        return {
            "scenes": None if self.scenes is None else list(self.scenes),
            "resolution": self.resolution,
            "profile": self.profile,
            "robot": PROFILES[self.profile].robot,
        }

    def tests(self) -> list[mrpb.MrpbTest]:
        """The selected available tests, in file order."""
        out = [t for t in _mrpb_tests() if t.available]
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
        world_map = str(mrpb.map_yaml(t.world_scene, self.resolution))
        world: dict[str, Any] = {"map": world_map, "unknown_is_occupied": True}
        if t.kind == "partially_unknown":
            world["prior_map"] = str(mrpb.map_yaml(t.prior_scene, self.resolution))
        return {
            "name": f"mrpb-{t.name}",
            "description": f"MRPB {t.kind} scene {t.scene}, test {t.test}.",
            **PROFILES[self.profile].sections(),
            "start": [round(float(v), 6) for v in t.start],
            "goal": [round(float(v), 6) for v in t.goal[:2]],
            "world": world,
            "sim": {"dt": 0.02, "control_period": 0.1, "max_time": 600.0, "goal_tolerance": 0.2},
            "seed": int(seed),
        }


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

    grid = scenario.world.grid
    assert grid is not None
    xy = np.column_stack([result.log["x"], result.log["y"]])
    d = DistanceField(grid).query(xy) if len(xy) else np.zeros(0)
    # DistanceField measures to the cell's edge; MRPB measures centre to centre.
    d = d + 0.5 * grid.resolution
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
    from hinav.bench.report import fmt_rate, fmt_stat

    lines = [
        "### MRPB 1.0 metrics",
        "",
        "Over the completed runs (mean ± 95 % CI) and, in brackets, the successful ones' "
        f"mean. d_o: least centre-to-obstacle distance; p_o: MRPB's share of time with "
        "d < d_safe (radius + margin + half a cell: 0.30 m for the paper's robot, the "
        "footprint within its margin of an obstacle); T: travel time; "
        "C: planning layer + tracker "
        "time per cycle (wall clock, this machine); f_ps, f_vs: path and velocity "
        "smoothness. Not available: the 7 tests of the dynamic scenes "
        f"({', '.join(mrpb.DYNAMIC_SCENES)}): their pedestrians exist only as Gazebo plugins.",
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


# ============================================================================ suites

SUITES.register("barn")(
    Suite(
        name="barn",
        description="BARN: 300 static worlds (cylinders via lidar only), Jackal and paper "
        "robot, challenge score; --worlds start:stop:step",
        default_trials=barn.N_WORLDS,
        methods=(*_stacks(JACKAL, JACKAL_LAYER_PARAMS), *_stacks(PAPER_ROBOT)),
        generator=BarnWorlds(),
        metrics=(
            "success",
            "barn_score",
            "barn_score_4ot",
            "barn_collision",
            "barn_timeout",
            "time_s",
            "min_clearance_m",
        ),
        extra_metrics=barn_metrics,
        estimated_s=3.0,
        select=select_barn,
        report=barn_report,
    )
)

SUITES.register("mrpb")(
    Suite(
        name="mrpb",
        description="MRPB 1.0: 25 static / partially-unknown start-goal tests on the 10 cm "
        "maps, MRPB's metrics; --worlds scene,scene",
        default_trials=25,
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
    )
)


__all__ = [
    "JACKAL",
    "PAPER_ROBOT",
    "PIONEER",
    "PROFILES",
    "BarnWorlds",
    "MrpbTests",
    "RobotProfile",
    "barn_metrics",
    "barn_report",
    "mrpb_metrics",
    "mrpb_report",
    "mrpb_safety",
    "parse_scenes",
    "parse_worlds",
    "select_barn",
    "select_mrpb",
]
