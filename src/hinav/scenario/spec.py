"""Scenario files: the YAML schema, strict validation, and building the runtime objects.

A scenario names a robot, a start and a goal, a world (bounds, an optional map_server map,
static and moving obstacles), the sensor, simulation settings, the planner and
controller with their parameters, the stack's safety layer (``safety:``,
:class:`~hinav.nav.safety.SafetyConfig`, on by default) and the faults injected into the
episode (``faults:``, :class:`~hinav.sim.faults.FaultsConfig`, none by default). Every
key is validated: an unknown key, a wrong type or an impossible value is an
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
from typing import Annotated, Literal

import numpy as np
from pydantic import AllowInfNan, Field, Strict, model_validator

from hinav._types import FloatArray
from hinav.config import (
    Bool,
    Config,
    NonNegFloat,
    PosFloat,
    Str,
    validate,
)
from hinav.core.collision import footprint_collides
from hinav.core.geometry import segments_self_intersect, signed_area
from hinav.core.lidar import LidarConfig
from hinav.core.models import Bicycle, Footprint, Robot, RobotLimits, Unicycle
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
from hinav.nav.safety import SafetyConfig
from hinav.scenario.components import ComponentSpec, ControllerSpec, PlannerSpec
from hinav.scenario.faults import FaultsConfig

MAX_COORDINATE = 1e6
"""[m] Largest |coordinate| and length in a scenario (larger ones overflow the geometry)."""
MAX_SPEED = 100.0
"""[m/s, rad/s] Largest speed and yaw rate (robot limits, moving obstacles)."""
MAX_ACCEL = 1000.0
"""[m/s^2, rad/s^2] Largest acceleration limit."""

Coord = Annotated[float, Strict(), AllowInfNan(False), Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Length = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0.0, le=MAX_COORDINATE)]
Point = tuple[Coord, Coord]
PosePoint = tuple[Coord, Coord, Coord]

BUILTIN_PACKAGE = "hinav.data.scenarios"
DEFAULT_SCENARIO = "aisle"
"""The built-in scenario ``hinav run`` uses when none is given."""


# ============================================================================ schema


class RobotSpec(RobotLimits):
    """``robot:``: model, footprint and limits (the limits are :class:`RobotLimits`)."""

    model: Literal["unicycle", "bicycle"] = Field(
        "unicycle", description="Kinematic model: unicycle (differential drive) or bicycle."
    )
    radius: Length | None = Field(
        None, description="Circular footprint radius [m]; default 0.15 unless footprint is set."
    )
    footprint: list[Point] | None = Field(
        None, min_length=3, description="Polygon footprint [[x, y], ...] in the body frame [m]."
    )
    safety_margin: NonNegFloat = Field(
        0.1, description="Distance kept from obstacles on top of the footprint [m]."
    )
    wheelbase: Length = Field(0.3, description="Bicycle only: axle distance L_f + L_r [m].")
    max_steer: PosFloat = Field(0.6, lt=float(np.pi / 2), description="Bicycle only: [rad].")

    @model_validator(mode="after")
    def _shape(self) -> RobotSpec:
        if self.radius is not None and self.footprint is not None:
            raise ValueError("give either radius or footprint, not both")
        if self.footprint is not None:
            poly = np.asarray(self.footprint, dtype=float)
            if abs(signed_area(poly)) < 1e-9 or segments_self_intersect(poly):
                raise ValueError("footprint must be a simple polygon with non-zero area")
        if self.max_speed < 0 or self.min_speed > 0:
            raise ValueError("need min_speed <= 0 <= max_speed")
        for key, bound in (
            ("max_speed", MAX_SPEED),
            ("max_yaw_rate", MAX_SPEED),
            ("max_accel", MAX_ACCEL),
            ("max_yaw_accel", MAX_ACCEL),
            ("max_decel", MAX_ACCEL),
            ("safety_margin", MAX_COORDINATE),
        ):  # beyond these the kinematics and the solvers overflow
            value = getattr(self, key)
            if value is not None and abs(value) > bound:
                raise ValueError(f"{key} must be at most {bound:g}")
        if abs(self.min_speed) > MAX_SPEED:
            raise ValueError(f"min_speed must be at least -{MAX_SPEED:g}")
        return self

    def build(self) -> Robot:
        limits = RobotLimits.model_validate({k: getattr(self, k) for k in RobotLimits.model_fields})
        model: Unicycle
        if self.model == "bicycle":
            model = Bicycle(limits=limits, wheelbase=self.wheelbase, max_steer=self.max_steer)
        else:
            model = Unicycle(limits=limits)
        if self.footprint is not None:
            footprint = Footprint(polygon=np.asarray(self.footprint, dtype=float))
        else:
            footprint = Footprint.circle(self.radius if self.radius is not None else 0.15)
        return Robot(model=model, footprint=footprint, safety_margin=self.safety_margin)


class CircleSpec(Config):
    center: Point = Field(description="Centre [x, y] [m].")
    radius: Length = Field(description="Radius [m].")


class PolygonSpec(Config):
    points: list[Point] = Field(min_length=3, description="Vertices [[x, y], ...] [m].")

    @model_validator(mode="after")
    def _simple(self) -> PolygonSpec:
        poly = np.asarray(self.points, dtype=float)
        if abs(signed_area(poly)) < 1e-12:
            raise ValueError("polygon has zero area")
        if segments_self_intersect(poly):
            raise ValueError("polygon edges cross each other")
        return self


class BoxSpec(Config):
    """An axis-aligned box (shorthand for a rectangle polygon), optionally rotated."""

    center: Point = Field(description="Centre [x, y] [m].")
    size: Point = Field(description="[length along x, width along y] [m].")
    yaw: Coord = Field(0.0, description="Rotation [rad].")

    @model_validator(mode="after")
    def _positive(self) -> BoxSpec:
        if not (self.size[0] > 0 and self.size[1] > 0):
            raise ValueError("box size must be positive")
        return self

    def polygon(self) -> FloatArray:
        hx, hy = 0.5 * self.size[0], 0.5 * self.size[1]
        corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])[::-1]
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.asarray(corners @ np.array([[c, s], [-s, c]]) + np.asarray(self.center))


class MovingShapeSpec(Config):
    radius: Length = Field(description="Disc radius [m].")


class MovingSpec(Config):
    """A moving obstacle: a disc or polygon following waypoints."""

    circle: MovingShapeSpec | None = Field(None, description="Disc shape.")
    polygon: PolygonSpec | None = Field(
        None, description="Polygon shape in the obstacle's frame, centred on the waypoints [m]."
    )
    waypoints: list[Point] = Field(min_length=1, description="Waypoints [[x, y], ...] [m].")
    speed: NonNegFloat = Field(
        le=MAX_SPEED, description="Speed along the waypoints [m/s] (at most 100)."
    )
    mode: Literal["once", "loop", "pingpong"] = Field(
        "pingpong", description="once, loop (back to the first waypoint) or pingpong."
    )
    start_time: NonNegFloat = Field(0.0, description="When it starts to move [s].")
    name: Str = Field("", description="Label for plots and logs.")

    @model_validator(mode="after")
    def _one_shape(self) -> MovingSpec:
        if (self.circle is None) == (self.polygon is None):
            raise ValueError("give exactly one of circle or polygon")
        return self


class ObstacleSpec(Config):
    """One list entry of ``world.obstacles``: exactly one of the keys."""

    circle: CircleSpec | None = None
    polygon: PolygonSpec | None = None
    box: BoxSpec | None = None
    moving: MovingSpec | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> ObstacleSpec:
        given = [k for k in ("circle", "polygon", "box", "moving") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("each obstacle has exactly one of: circle, polygon, box, moving")
        return self


class WorldSpec(Config):
    """``world:``."""

    bounds: tuple[Coord, Coord, Coord, Coord] | None = Field(
        None,
        description="[xmin, ymin, xmax, ymax] [m]; leaving them is a collision. "
        "Default: the map's extent, or the geometry with a 2 m margin.",
    )
    map: Str | None = Field(None, description="map_server YAML, relative to the scenario file.")
    prior_map: Str | None = Field(
        None, description="The map the robot is given, if it differs from the true map."
    )
    map_known: Bool = Field(
        True, description="Whether the robot knows the map (false: it sees it only by lidar)."
    )
    unknown_is_occupied: Bool = Field(
        False, description="Whether unknown map cells are obstacles in the simulated world."
    )
    obstacles: list[ObstacleSpec] = Field(default_factory=list)

    @model_validator(mode="after")
    def _bounds_ordered(self) -> WorldSpec:
        if self.bounds is not None:
            x0, y0, x1, y1 = self.bounds
            if not (x1 > x0 and y1 > y0):
                raise ValueError("bounds must be [xmin, ymin, xmax, ymax] with max > min")
        return self


class SensorSpec(Config):
    lidar: LidarConfig = Field(default_factory=LidarConfig)


class ProgressSpec(Config):
    """Progress checker: ``stuck`` when the robot moved less than ``distance`` in ``time``."""

    distance: PosFloat = Field(0.3, description="Required movement [m].")
    time: PosFloat = Field(20.0, description="Window [s].")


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

    name: Str = Field("scenario", description="Scenario name.")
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
    seed: int = Field(
        0, strict=True, ge=0, description="Default seed for noise and random worlds (>= 0)."
    )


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
    """A path to an existing file, or the file of a built-in scenario name."""
    if name_or_path is None:
        return builtin_path(DEFAULT_SCENARIO)
    p = FsPath(name_or_path)
    if p.exists() or p.suffix in (".yaml", ".yml") or "/" in str(name_or_path):
        return p
    return builtin_path(str(name_or_path))


def load_scenario(name_or_path: str | FsPath | None = None) -> Scenario:
    """Read, validate and build a scenario file (or a built-in scenario by name)."""
    path = resolve_scenario(name_or_path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError("a scenario file must be a YAML mapping", source=path)
    spec = validate(ScenarioSpec, data, source=path)
    return build_scenario(spec, source=path)


def _load_grid(
    ref: str, base: FsPath | None, source: str, field: str, unknown_is_occupied: bool
) -> OccupancyGrid:
    from hinav.io.mapio import load_map

    map_path = FsPath(ref)
    if not map_path.is_absolute() and base is not None:
        map_path = base / map_path
    if not map_path.is_file():
        raise InputError(f"map file not found: {map_path}", source=source, field=field)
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
