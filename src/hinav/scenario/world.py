"""The robot and world sections of a scenario (``robot:``, ``world:``) and the bounds and
coordinate types every section uses.

``world.people`` (:class:`PersonSpec`) are pedestrians that walk to their goals with the
social force model, ``world.crowd`` (:class:`CrowdConfig`) its parameters; the model is
:mod:`hinav.sim.crowd`. Its forces are written per unit mass, so every strength is an
acceleration [m/s^2]; a range is the length [m] over which a repulsion falls by a factor e.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import (
    AllowInfNan,
    Field,
    Strict,
    ValidationInfo,
    field_validator,
    model_validator,
)

from hinav._types import FloatArray
from hinav.config import Bool, Config, NonNegFloat, PosFloat, Str, UnitFloat
from hinav.core.geometry import segments_self_intersect, signed_area
from hinav.core.models import Bicycle, Footprint, Robot, RobotLimits, Unicycle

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


_BOUNDS = {
    "max_speed": (MAX_SPEED, "m/s"),
    "min_speed": (MAX_SPEED, "m/s"),
    "max_yaw_rate": (MAX_SPEED, "rad/s"),
    "max_accel": (MAX_ACCEL, "m/s^2"),
    "max_yaw_accel": (MAX_ACCEL, "rad/s^2"),
    "max_decel": (MAX_ACCEL, "m/s^2"),
    "safety_margin": (MAX_COORDINATE, "m"),
}
"""Largest magnitudes of the robot's limits, with their units."""


class ActuationSpec(Config):
    """``robot.actuation``: how the drive follows a command (see
    :class:`hinav.core.drive.Actuation`). Both 0, the default: at once (the exact plant).
    A typical differential-drive base: ``delay: 0.05``, ``time_constant: 0.1``."""

    delay: NonNegFloat = Field(0.0, le=1.0, description="Dead time on each command [s].")
    time_constant: NonNegFloat = Field(
        0.0, le=10.0, description="First-order lag of the velocity loop [s]."
    )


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
    actuation: ActuationSpec = Field(
        default_factory=ActuationSpec,
        description="The drive's dead time and lag on each command (realistic actuation).",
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
        return self

    @field_validator(*_BOUNDS)
    @classmethod
    def _bounded(cls, value: float | None, info: ValidationInfo) -> float | None:
        # beyond these the kinematics and the solvers overflow
        bound, unit = _BOUNDS[str(info.field_name)]
        if value is not None and abs(value) > bound:
            raise ValueError(f"must be within +-{bound:g} [{unit}], got {value!r}")
        return value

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
        return Robot(
            model=model,
            footprint=footprint,
            safety_margin=self.safety_margin,
            actuation_delay=self.actuation.delay,
            actuation_time_constant=self.actuation.time_constant,
        )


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


MAX_WALKING_SPEED = 5.0
"""[m/s] Largest desired walking speed of a person (a sprint; people walk at about 1.3)."""

Strength = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0.0, le=1000.0)]
"""[m/s^2] A repulsion's strength (forces per unit mass)."""
Range = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0.01, le=100.0)]
"""[m] A repulsion's range."""
SpeedFactor = Annotated[float, Strict(), AllowInfNan(False), Field(ge=1.0, le=3.0)]
"""[-] A person's speed cap over its desired speed."""


class PersonSpec(Config):
    """One person of ``world.people``: walks from ``start`` to ``goals[0]``, ``goals[1]``...

    Without ``start`` the person starts at the first goal and walks to the second.
    """

    goals: list[Point] = Field(
        min_length=1, description="Goals [[x, y], ...] [m], walked to in turn."
    )
    speed: PosFloat = Field(
        1.2, le=MAX_WALKING_SPEED, description="Desired walking speed v0 [m/s] (at most 5)."
    )
    start: Point | None = Field(
        None, description="Start position [x, y] [m]; default the first goal."
    )
    start_time: NonNegFloat = Field(
        0.0, description="When the person starts to walk [s]; stands still before."
    )
    radius: PosFloat = Field(0.25, le=1.0, description="Body radius [m] (collisions).")
    reactive: Bool = Field(
        True,
        description="Whether the person sees the robot and keeps away from it "
        "(false: oblivious, the worst case).",
    )
    mode: Literal["once", "loop", "pingpong"] = Field(
        "pingpong",
        description="After the last goal: once (stay there), loop (on to the first goal) "
        "or pingpong (back through the goals in reverse).",
    )
    body: Literal["disc", "legs"] = Field(
        "disc",
        description="What the lidar sees: the body disc, or two legs (small discs that "
        "swing with the gait); collisions always use the body disc.",
    )
    name: Str = Field("", description="Label for plots and logs (default person<i>).")


class CrowdConfig(Config):
    """``world.crowd``: the social force model's parameters, shared by all people.

    The repulsion between a person ``i`` and another body ``j`` at centre distance ``d``
    is ``A exp((r_i + r_j - d) / B)`` along the line from ``j`` to ``i``, weighted by the
    anisotropy ``lambda + (1 - lambda) (1 + cos(phi)) / 2`` (``phi`` the angle between
    the person's walking direction and the direction to ``j``). The defaults are of the
    order of the values fitted to observed pedestrians in the literature (Helbing and
    Molnar 1995; Helbing, Farkas and Vicsek 2000; Johansson, Helbing and Shukla 2007).
    """

    relaxation_time: PosFloat = Field(
        0.5, le=10.0, description="tau: time to reach the desired velocity [s]."
    )
    person_strength: Strength = Field(
        2.0, description="A: repulsion between people at contact [m/s^2]."
    )
    person_range: Range = Field(0.3, description="B: range of the repulsion between people [m].")
    anisotropy: UnitFloat = Field(
        0.35,
        description="lambda: weight of what is behind a person against what is ahead "
        "(0: ignored, 1: isotropic) [-].",
    )
    wall_strength: Strength = Field(
        10.0, description="Repulsion from static obstacles at contact [m/s^2]."
    )
    wall_range: Range = Field(0.2, description="Range of the repulsion from static obstacles [m].")
    robot_strength: Strength = Field(
        5.0, description="Repulsion from the robot at contact (reactive people) [m/s^2]."
    )
    robot_range: Range = Field(0.5, description="Range of the repulsion from the robot [m].")
    goal_radius: PosFloat = Field(
        0.3, le=10.0, description="A goal is reached within this distance [m]."
    )
    max_speed_factor: SpeedFactor = Field(
        1.3, description="A person's speed is capped at this times its desired speed [-]."
    )
    speed_noise: UnitFloat = Field(
        0.0,
        description="Relative standard deviation of each person's desired speed, drawn "
        "once per episode from the episode's seed [-] (0: the speeds as given).",
    )
    leg_radius: PosFloat = Field(0.06, le=0.5, description="Radius of a leg [m] (body: legs).")
    leg_offset: PosFloat = Field(
        0.15, le=1.0, description="Distance of each leg from the walking line [m]."
    )
    stride: NonNegFloat = Field(
        0.15, le=1.0, description="How far a leg swings ahead and behind at full speed [m]."
    )
    step_length: PosFloat = Field(
        0.7, le=5.0, description="Distance walked per step, one leg swing [m]."
    )

    @model_validator(mode="after")
    def _legs_inside(self) -> CrowdConfig:
        if self.leg_radius >= self.leg_offset:
            raise ValueError("leg_radius must be smaller than leg_offset (the legs overlap)")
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
    map: Str | None = Field(
        None,
        description="map_server YAML, relative to the scenario file, or the name of a map "
        "shipped with hinav (depot, turtlebot3_world).",
    )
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
    people: list[PersonSpec] = Field(
        default_factory=list,
        description="Pedestrians walking with the social force model (none by default).",
    )
    crowd: CrowdConfig = Field(
        default_factory=CrowdConfig, description="The social force model's parameters."
    )

    @model_validator(mode="after")
    def _bounds_ordered(self) -> WorldSpec:
        if self.bounds is not None:
            x0, y0, x1, y1 = self.bounds
            if not (x1 > x0 and y1 > y0):
                raise ValueError("bounds must be [xmin, ymin, xmax, ymax] with max > min")
        return self


__all__ = [
    "MAX_ACCEL",
    "MAX_COORDINATE",
    "MAX_SPEED",
    "MAX_WALKING_SPEED",
    "BoxSpec",
    "CircleSpec",
    "Coord",
    "CrowdConfig",
    "Length",
    "MovingShapeSpec",
    "MovingSpec",
    "ObstacleSpec",
    "PersonSpec",
    "Point",
    "PolygonSpec",
    "PosePoint",
    "RobotSpec",
    "WorldSpec",
]
