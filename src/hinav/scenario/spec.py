"""Scenario files: the YAML schema, strict validation, and building the runtime objects.

A scenario names a robot, a start and a goal, a world (bounds, an optional map_server map,
static and moving obstacles, people walking with the social force model), the sensor,
simulation settings, the planner and controller with their parameters, the stack's safety
layer (``safety:``, :class:`~hinav.nav.safety.SafetyConfig`, on by default), the faults
injected into the episode (``faults:``, :class:`~hinav.sim.faults.FaultsConfig`, none by
default) and the global replanning on a costmap from the scan (``replanning:``,
:class:`~hinav.nav.replanning.ReplanningConfig`, off by default). Every key is
validated: an unknown key, a wrong type or an impossible value is an
:class:`~hinav.errors.InputError` naming the file and the key's path
(``world.obstacles[2].circle.radius``). The start and goal are checked against the
world: a start whose footprint collides, or a goal inside an obstacle, is refused.

Example::

    name: aisle
    robot: {model: unicycle, radius: 0.15, max_speed: 0.3, max_yaw_rate: 1.0,
            max_accel: 0.5, max_yaw_accel: 2.0}
    start: [0.0, 0.0, 0.0]
    goal: [10.0, 0.0]
    global_path: {points: [[0, 0], [10, 0]]}
    world:
      bounds: [-2, -3, 12, 3]
      obstacles:
        - circle: {center: [5.0, 0.1], radius: 0.2}
        - moving: {circle: {radius: 0.25}, waypoints: [[7, -2], [7, 2]], speed: 0.4}
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from pydantic import (
    Field,
    field_validator,
    model_validator,
)

from hinav._types import FloatArray
from hinav.config import (
    MAX_SEED,
    Config,
    NonNegFloat,
    PosFloat,
    Str,
    validate,
)
from hinav.core.collision import footprint_collides
from hinav.core.lidar import LidarConfig
from hinav.core.models import Footprint, Robot
from hinav.core.path import Path, round_corners
from hinav.core.world import (
    CircleObstacle,
    MovingObstacle,
    OccupancyGrid,
    PolygonObstacle,
    World,
)
from hinav.errors import InputError
from hinav.io.yamlio import read_yaml
from hinav.nav.replanning import ReplanningConfig
from hinav.nav.safety import SafetyConfig
from hinav.scenario.components import ComponentSpec, ControllerSpec, PlannerSpec
from hinav.scenario.faults import FaultsConfig
from hinav.scenario.world import (
    MAX_COORDINATE,
    Length,
    Point,
    PosePoint,
    RobotSpec,
    WorldSpec,
)

BUILTIN_PACKAGE = "hinav.data.scenarios"
BUILTIN_MAPS = "hinav.data.maps"
DEFAULT_SCENARIO = "aisle"
"""The built-in scenario ``hinav run`` uses when none is given."""


# ============================================================================ schema


class SensorSpec(Config):
    lidar: LidarConfig = Field(default_factory=LidarConfig)


class ProgressSpec(Config):
    """Progress checker: ``stuck`` when the robot moved less than ``distance`` in ``time``."""

    distance: PosFloat = Field(0.3, description="Required movement [m].")
    time: PosFloat = Field(20.0, description="Window [s].")
    max_yield: PosFloat = Field(
        60.0,
        description="Waiting for a crossing mover (the planner yields) does not count as "
        "being stuck, up to this long without a break; then the episode ends "
        "``yield_timeout`` [s].",
    )


MAX_PATH_POINTS = 1_000_000
"""Most points of a resampled global path (its length over ``global_path.spacing``)."""

MAX_SUBSTEPS = 1000
"""Most physics steps per control period (``control_period / dt``)."""


class SimSpec(Config):
    """``sim:``: physics and episode settings."""

    dt: PosFloat = Field(0.02, le=1.0, description="Physics step [s] (at most 1 s).")
    control_period: PosFloat = Field(
        0.1, le=10.0, description="Control period T [s] (paper: 10 Hz; at most 10 s)."
    )
    max_time: PosFloat = Field(600.0, description="Episode time limit [s] (truncation).")
    goal_tolerance: PosFloat = Field(0.2, description="Goal reached within this distance [m].")
    yaw_tolerance: PosFloat | None = Field(
        None, description="If set, the goal yaw must also be matched within this [rad]."
    )
    progress: ProgressSpec = Field(default_factory=ProgressSpec)

    @model_validator(mode="after")
    def _multiple(self) -> SimSpec:
        ratio = self.control_period / self.dt
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ValueError("control_period must be a whole multiple of dt")
        if ratio > MAX_SUBSTEPS:  # each control period would take ages to simulate
            raise ValueError(f"control_period / dt must be at most {MAX_SUBSTEPS}")
        return self

    @property
    def substeps(self) -> int:
        return round(self.control_period / self.dt)


class GlobalPathSpec(Config):
    points: list[Point] | None = Field(
        None, min_length=2, description="Global path [[x, y], ...] [m]; planned if absent."
    )
    corner_radius: NonNegFloat = Field(
        0.0,
        le=MAX_COORDINATE,
        description="Round the corners of the points with arcs of this radius [m].",
    )
    spacing: Length = Field(0.05, description="Resampling spacing of the global path [m].")


class ScenarioSpec(Config):
    """A whole scenario file."""

    name: Str = Field(
        "scenario",
        min_length=1,
        max_length=100,
        description="Scenario name; it names the default output directory out/<name>, so "
        "it is one path component: no '/' or '\\', not '.' or '..', printable.",
    )
    description: Str = Field("", description="Free text.")
    robot: RobotSpec = Field(default_factory=RobotSpec)
    start: PosePoint = Field(description="Start pose [x, y, yaw] [m, m, rad].")
    goal: Point | PosePoint = Field(description="Goal [x, y] or [x, y, yaw].")
    global_path: GlobalPathSpec = Field(default_factory=GlobalPathSpec)
    world: WorldSpec = Field(default_factory=WorldSpec)
    sensor: SensorSpec = Field(default_factory=SensorSpec)
    sim: SimSpec = Field(default_factory=SimSpec)
    planner: PlannerSpec = Field(default_factory=PlannerSpec)
    controller: ControllerSpec = Field(default_factory=ControllerSpec)
    safety: SafetyConfig = Field(
        default_factory=SafetyConfig, description="The stack's safety layer (on by default)."
    )
    faults: FaultsConfig = Field(
        default_factory=FaultsConfig, description="Faults injected into the episode (none)."
    )
    replanning: ReplanningConfig = Field(
        default_factory=ReplanningConfig,
        description="A costmap from the scan and global replanning on it (off by default).",
    )
    seed: int = Field(
        0,
        strict=True,
        ge=0,
        le=MAX_SEED,
        description="Default seed for noise and random worlds (0 to 2**63 - 1).",
    )

    @field_validator("name")
    @classmethod
    def _one_path_component(cls, name: str) -> str:
        if name in (".", "..") or "/" in name or "\\" in name or not name.isprintable():
            raise ValueError(
                "must be one path component (no '/' or '\\', not '.' or '..', printable)"
            )
        return name


# ============================================================================ runtime


@dataclass(frozen=True)
class Scenario:
    """A validated scenario with its runtime objects built.

    Attributes:
        spec: The validated file contents.
        source: The file it came from (``None`` for generated scenarios).
        robot: Robot model and footprint.
        world: The true world the simulator uses.
        start: ``(3,)`` start pose [m, m, rad].
        goal: ``(2,)`` or ``(3,)`` goal [m, m(, rad)].
        global_path: The global path, or ``None`` when it must be planned on the map.
        prior_grid: The map the robot knows, or ``None``.
    """

    spec: ScenarioSpec
    source: FsPath | None
    robot: Robot
    world: World
    start: FloatArray
    goal: FloatArray
    global_path: Path | None
    prior_grid: OccupancyGrid | None

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def lidar(self) -> LidarConfig:
        return self.spec.sensor.lidar


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped with hinav."""
    files = resources.files(BUILTIN_PACKAGE)
    return sorted(p.name.removesuffix(".yaml") for p in files.iterdir() if p.name.endswith(".yaml"))


def builtin_maps() -> list[str]:
    """Names of the map_server maps shipped with hinav (``world: {map: NAME}``)."""
    files = resources.files(BUILTIN_MAPS)
    return sorted(p.name.removesuffix(".yaml") for p in files.iterdir() if p.name.endswith(".yaml"))


def resolve_map(ref: str, base: FsPath | None) -> FsPath:
    """The map_server YAML ``ref`` names: a path (relative to ``base``), else a map shipped
    with hinav by name (:func:`builtin_maps`); the path as given when neither exists."""
    path = FsPath(ref)
    if not path.is_absolute() and base is not None:
        path = base / path
    if not path.is_file() and ref in builtin_maps():
        return FsPath(str(resources.files(BUILTIN_MAPS) / f"{ref}.yaml"))
    return path


def builtin_path(name: str) -> FsPath:
    """The file of a built-in scenario."""
    ref = resources.files(BUILTIN_PACKAGE) / f"{name}.yaml"
    path = FsPath(str(ref))
    if not path.is_file():
        known = ", ".join(builtin_scenarios())
        raise InputError(
            f"no such scenario file or built-in scenario (built-in: {known})", source=name
        )
    return path


def resolve_scenario(name_or_path: str | FsPath | None) -> FsPath:
    """A path to an existing file, or the file of a built-in scenario name (also when a
    folder of that name is in the working directory: ``hinav run aisle --out aisle``)."""
    if name_or_path is None:
        return builtin_path(DEFAULT_SCENARIO)
    p = FsPath(name_or_path)
    if p.is_file() or p.suffix in (".yaml", ".yml") or "/" in str(name_or_path):
        return p
    if p.is_dir() and str(name_or_path) not in builtin_scenarios():
        raise InputError("is a folder, not a scenario file", source=p)
    return builtin_path(str(name_or_path))  # a built-in name wins over a folder of it


def load_scenario(name_or_path: str | FsPath | None = None, *, data: Any = None) -> Scenario:
    """Read, validate and build a scenario file (or a built-in scenario by name).

    Args:
        name_or_path: The file, or a built-in name (default: :data:`DEFAULT_SCENARIO`).
        data: The file's parsed YAML, if the caller has read it already (parsed once).
    """
    path = resolve_scenario(name_or_path)
    if data is None:
        data = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError("a scenario file must be a YAML mapping", source=path)
    spec = validate(ScenarioSpec, data, source=path)
    return build_scenario(spec, source=path)


def _load_grid(
    ref: str, base: FsPath | None, source: str, field: str, unknown_is_occupied: bool
) -> OccupancyGrid:
    from hinav.io.mapio import load_map

    map_path = resolve_map(ref, base)
    if not map_path.is_file():
        known = ", ".join(builtin_maps())
        raise InputError(
            f"map file not found: {map_path} (built-in maps: {known})", source=source, field=field
        )
    grid = load_map(map_path).grid
    if unknown_is_occupied:
        grid = OccupancyGrid(
            data=grid.data,
            resolution=grid.resolution,
            origin=grid.origin,
            occupied_threshold=grid.occupied_threshold,
            unknown_is_occupied=True,
        )
    return grid


def _resampled(path: Path, spacing: float, what: str, src: str) -> Path:
    """``path`` resampled every ``spacing`` [m], refused when that makes more than
    :data:`MAX_PATH_POINTS` points (``what`` names the path in the message)."""
    if path.length / spacing > MAX_PATH_POINTS:
        raise InputError(
            f"the {what} ({path.length:.4g} m) would have more than "
            f"{MAX_PATH_POINTS} points at this spacing",
            source=src,
            field="global_path.spacing",
        )
    return path.resample(spacing)


def build_scenario(spec: ScenarioSpec, *, source: FsPath | None = None) -> Scenario:
    """Build the runtime objects of a validated spec and check start and goal."""
    src = str(source) if source is not None else spec.name
    base = source.parent if source is not None else None
    robot = spec.robot.build()

    circles: list[CircleObstacle] = []
    polygons: list[PolygonObstacle] = []
    moving: list[MovingObstacle] = []
    for i, ob in enumerate(spec.world.obstacles):
        if ob.circle is not None:
            circles.append(CircleObstacle(center=ob.circle.center, radius=ob.circle.radius))
        elif ob.polygon is not None:
            polygons.append(PolygonObstacle(np.asarray(ob.polygon.points, dtype=float)))
        elif ob.box is not None:
            polygons.append(PolygonObstacle(ob.box.polygon()))
        elif ob.moving is not None:
            m = ob.moving
            moving.append(
                MovingObstacle(
                    waypoints=np.asarray(m.waypoints, dtype=float),
                    speed=m.speed,
                    mode=m.mode,
                    radius=m.circle.radius if m.circle is not None else None,
                    polygon=(
                        np.asarray(m.polygon.points, dtype=float) if m.polygon is not None else None
                    ),
                    start_time=m.start_time,
                    name=m.name or f"moving{i}",
                )
            )

    grid = None
    if spec.world.map is not None:
        grid = _load_grid(spec.world.map, base, src, "world.map", spec.world.unknown_is_occupied)
    prior: OccupancyGrid | None = None
    if spec.world.prior_map is not None:
        prior = _load_grid(spec.world.prior_map, base, src, "world.prior_map", False)
    elif spec.world.map_known:
        prior = grid

    bounds = spec.world.bounds
    if bounds is None:
        bounds = _default_bounds(spec, grid, circles, polygons, moving)
    world = World(
        bounds=bounds,
        circles=tuple(circles),
        polygons=tuple(polygons),
        moving=tuple(moving),
        grid=grid,
    )

    start = np.asarray(spec.start, dtype=float)
    goal = np.asarray(spec.goal, dtype=float)
    snap = world.snapshot(0.0)
    if not world.in_bounds(start[:2]):
        raise InputError("start is outside world.bounds", source=src, field="start")
    if not world.in_bounds(goal[:2]):
        raise InputError("goal is outside world.bounds", source=src, field="goal")
    if footprint_collides(robot.footprint, start, snap):
        raise InputError(
            "the robot's footprint collides with an obstacle at the start",
            source=src,
            field="start",
        )
    _check_people(spec, robot, start, src)
    goal_pose = np.array([goal[0], goal[1], goal[2] if len(goal) > 2 else 0.0])
    static = world.static_snapshot()
    if footprint_collides(Footprint.circle(1e-3), goal_pose, static):
        raise InputError("the goal lies inside an obstacle", source=src, field="goal")

    global_path: Path | None = None
    if spec.global_path.points is not None:
        try:
            pts = np.asarray(spec.global_path.points, dtype=float)
            if spec.global_path.corner_radius > 0:
                pts = round_corners(pts, spec.global_path.corner_radius)
            global_path = Path(pts)
        except ValueError as exc:
            raise InputError(str(exc), source=src, field="global_path.points") from None
        global_path = _resampled(global_path, spec.global_path.spacing, "global path", src)
    elif grid is None and prior is None:
        # No map to plan on: the straight line from start to goal is the global path.
        line = Path(np.vstack([start[:2], goal[:2]]))
        global_path = _resampled(line, spec.global_path.spacing, "straight global path", src)
    return Scenario(
        spec=spec,
        source=source,
        robot=robot,
        world=world,
        start=start,
        goal=goal,
        global_path=global_path,
        prior_grid=prior,
    )


def _check_people(spec: ScenarioSpec, robot: Robot, start: FloatArray, src: str) -> None:
    """Refuse a person who starts on the robot (an unavoidable collision at time 0)."""
    for i, person in enumerate(spec.world.people):
        at = np.asarray(person.start if person.start is not None else person.goals[0])
        disc = World(
            bounds=(-np.inf, -np.inf, np.inf, np.inf),
            circles=(CircleObstacle(center=(float(at[0]), float(at[1])), radius=person.radius),),
        )
        if footprint_collides(robot.footprint, start, disc.static_snapshot()):
            field = "start" if person.start is not None else "goals"
            raise InputError(
                "the person starts on the robot's footprint at its start",
                source=src,
                field=f"world.people[{i}].{field}",
            )


def _default_bounds(
    spec: ScenarioSpec,
    grid: OccupancyGrid | None,
    circles: list[CircleObstacle],
    polygons: list[PolygonObstacle],
    moving: list[MovingObstacle],
) -> tuple[float, float, float, float]:
    if grid is not None:
        return grid.extent
    pts = [np.asarray(spec.start[:2]), np.asarray(spec.goal[:2])]
    pts += [np.asarray(c.center) for c in circles]
    pts += [p.points for p in polygons]
    pts += [m.waypoints for m in moving]
    for person in spec.world.people:
        pts.append(np.asarray(person.goals, dtype=float))
        if person.start is not None:
            pts.append(np.asarray(person.start, dtype=float))
    if spec.global_path.points is not None:
        pts.append(np.asarray(spec.global_path.points))
    allp = np.vstack([np.atleast_2d(p) for p in pts])
    lo = allp.min(axis=0) - 2.0
    hi = allp.max(axis=0) + 2.0
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


__all__ = [
    "ComponentSpec",
    "ControllerSpec",
    "PlannerSpec",
    "Scenario",
    "ScenarioSpec",
    "build_scenario",
    "builtin_scenarios",
    "load_scenario",
    "resolve_scenario",
]
