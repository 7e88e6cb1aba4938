"""Worlds: static circles and polygons, moving obstacles, and an occupancy grid.

Everything is in the world frame, metres and radians. A :class:`World` is immutable; its
geometry at a time ``t`` [s] is a :class:`Snapshot` (moving obstacles placed where they are
at ``t``), which the lidar and the collision checks consume.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Literal

import numpy as np

from hinav._types import BoolArray, FloatArray, IntArray
from hinav.core.geometry import polygon_edges, signed_area
from hinav.core.path import Path

MotionMode = Literal["once", "loop", "pingpong"]


@dataclass(frozen=True)
class OccupancyGrid:
    """A 2-D occupancy grid in nav_msgs/OccupancyGrid conventions.

    Row 0 is the *lowest* y (the image's last row); cell ``(row, col)`` has its centre at
    ``origin + ((col + 0.5) * resolution, (row + 0.5) * resolution)``.

    Attributes:
        data: ``(H, W)`` int16 cell values: 0..100 occupancy probability in percent,
            -1 unknown (``raw`` mode maps keep the pixel value 0..255 instead).
        resolution: Cell size [m].
        origin: World position ``(x, y)`` [m] of the lower-left corner of cell (0, 0).
        occupied_threshold: Cells with ``data >= occupied_threshold`` are obstacles
            (nav2's static layer: ``lethal_cost_threshold``, default 100).
        unknown_is_occupied: Whether unknown (-1) cells count as obstacles.
    """

    data: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    occupied_threshold: int = 100
    unknown_is_occupied: bool = False

    def __post_init__(self) -> None:
        if self.data.ndim != 2:
            raise ValueError("occupancy grid data must be 2-D")
        if not self.resolution > 0:
            raise ValueError("resolution must be > 0 [m]")

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.data.shape[0]), int(self.data.shape[1]))

    @property
    def width_m(self) -> float:
        return self.shape[1] * self.resolution

    @property
    def height_m(self) -> float:
        return self.shape[0] * self.resolution

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of the grid."""
        x0, y0 = self.origin
        return (x0, y0, x0 + self.width_m, y0 + self.height_m)

    @cached_property
    def occupied(self) -> BoolArray:
        """``(H, W)`` obstacle mask."""
        occ = self.data >= self.occupied_threshold
        if self.unknown_is_occupied:
            occ |= self.data < 0
        return np.asarray(occ)

    @cached_property
    def unknown(self) -> BoolArray:
        return np.asarray(self.data < 0)

    def world_to_cell(self, points: FloatArray) -> tuple[np.ndarray, np.ndarray]:
        """``(row, col)`` integer indices of points ``(..., 2)`` [m] (may be out of range)."""
        p = np.asarray(points, dtype=float)
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((p[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return row, col

    def cell_centers(self, rows: np.ndarray, cols: np.ndarray) -> FloatArray:
        """World positions ``(..., 2)`` [m] of cell centres."""
        x = self.origin[0] + (np.asarray(cols) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(rows) + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def in_bounds(self, rows: np.ndarray, cols: np.ndarray) -> BoolArray:
        h, w = self.shape
        r, c = np.asarray(rows), np.asarray(cols)
        return np.asarray((r >= 0) & (r < h) & (c >= 0) & (c < w))

    def is_occupied(self, points: FloatArray) -> BoolArray:
        """Whether points ``(..., 2)`` [m] fall in obstacle cells (outside the grid: free)."""
        r, c = self.world_to_cell(points)
        inside = self.in_bounds(r, c)
        out = np.zeros(r.shape, dtype=bool)
        out[inside] = self.occupied[r[inside], c[inside]]
        return out

    def with_occupancy(self, occupied: BoolArray) -> OccupancyGrid:
        """A grid of the same geometry whose cells are 100 where ``occupied``, else 0."""
        data = np.where(occupied, 100, 0).astype(np.int16)
        return OccupancyGrid(data=data, resolution=self.resolution, origin=self.origin)


@dataclass(frozen=True)
class CircleObstacle:
    """A static disc: centre ``(2,)`` [m], radius [m]."""

    center: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class PolygonObstacle:
    """A static simple polygon ``(M, 2)`` [m], stored counter-clockwise."""

    points: FloatArray

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if signed_area(pts) < 0:
            pts = pts[::-1]
        object.__setattr__(self, "points", np.ascontiguousarray(pts))


@dataclass(frozen=True)
class MovingObstacle:
    """An obstacle that follows waypoints at a constant speed.

    The shape is a disc (``radius``) or a polygon (``polygon``, in the obstacle's own frame,
    translated with it; it does not rotate). The obstacle starts at the first waypoint at
    ``start_time`` (it waits there before) and then moves along the waypoint polyline:

    * ``once``: to the last waypoint, then stays there;
    * ``loop``: to the last waypoint, back to the first, and again;
    * ``pingpong``: to the last waypoint and back along the same polyline, and again.

    Attributes:
        waypoints: ``(M, 2)`` [m], M >= 1 (one waypoint: a still obstacle).
        speed: Speed along the polyline [m/s].
        mode: ``once``, ``loop`` or ``pingpong``.
        radius: Disc radius [m], or ``None``.
        polygon: ``(P, 2)`` outline [m] in the obstacle frame, or ``None``.
        start_time: Time at which it starts to move [s].
        name: A label for plots and logs.
    """

    waypoints: FloatArray
    speed: float
    mode: MotionMode = "pingpong"
    radius: float | None = None
    polygon: FloatArray | None = None
    start_time: float = 0.0
    name: str = ""
    _track: Path | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        wp = np.atleast_2d(np.asarray(self.waypoints, dtype=float))
        if wp.shape[1] != 2:
            raise ValueError("waypoints must be (M, 2)")
        if (self.radius is None) == (self.polygon is None):
            raise ValueError("a moving obstacle has either a radius or a polygon")
        if self.speed < 0:
            raise ValueError("speed must be >= 0 [m/s]")
        object.__setattr__(self, "waypoints", wp)
        pts = wp if self.mode != "loop" else np.vstack([wp, wp[:1]])
        moving = len(wp) >= 2 and np.any(np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9)
        object.__setattr__(self, "_track", Path(pts) if moving else None)
        if self.polygon is not None:
            object.__setattr__(self, "polygon", PolygonObstacle(self.polygon).points)

    def _arc(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Arc length along the track and direction sign (+1 forward, -1 back) at ``t``."""
        assert self._track is not None
        length = self._track.length
        travelled = self.speed * np.maximum(np.asarray(t, dtype=float) - self.start_time, 0.0)
        if self.mode == "once":
            return np.minimum(travelled, length), np.where(travelled < length, 1.0, 0.0)
        if self.mode == "loop":
            return np.mod(travelled, length), np.ones_like(travelled)
        phase = np.mod(travelled, 2.0 * length)
        forward = phase <= length
        return np.where(forward, phase, 2.0 * length - phase), np.where(forward, 1.0, -1.0)

    def position_at(self, t: FloatArray | float) -> FloatArray:
        """Position(s) ``(..., 2)`` [m] of the obstacle's reference point at time(s) ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self._track is None:
            return np.broadcast_to(self.waypoints[0], (*t.shape, 2)).copy()
        s, _ = self._arc(t)
        return self._track.point_at(s)

    def velocity_at(self, t: FloatArray | float) -> FloatArray:
        """Velocity ``(..., 2)`` [m/s] at time(s) ``t`` [s]; zero while waiting or stopped."""
        t = np.asarray(t, dtype=float)
        if self._track is None or self.speed == 0:
            return np.zeros((*t.shape, 2))
        s, sign = self._arc(t)
        heading = self._track.segment_heading_at(s)
        started = (t >= self.start_time).astype(float)
        v = self.speed * sign * started
        return np.stack([v * np.cos(heading), v * np.sin(heading)], axis=-1)

    def _state_one(self, t: float) -> tuple[float, float, float, float]:
        """``(x, y, vx, vy)`` [m, m, m/s, m/s] at one time ``t`` [s]: :meth:`position_at`
        and :meth:`velocity_at` in plain floats, one arc evaluation (the same values)."""
        if self._track is None:
            x, y = float(self.waypoints[0, 0]), float(self.waypoints[0, 1])
            return x, y, 0.0, 0.0
        track = self._track
        length = track.length
        travelled = self.speed * max(t - self.start_time, 0.0)
        if self.mode == "once":
            s, sign = min(travelled, length), (1.0 if travelled < length else 0.0)
        elif self.mode == "loop":
            s, sign = travelled % length, 1.0
        else:
            phase = travelled % (2.0 * length)
            forward = phase <= length
            s, sign = (phase, 1.0) if forward else (2.0 * length - phase, -1.0)
        point, i = track.point_and_segment(s)
        if self.speed == 0:
            return float(point[0]), float(point[1]), 0.0, 0.0
        heading = track.segment_headings[i]
        v = self.speed * sign * (1.0 if t >= self.start_time else 0.0)
        return (
            float(point[0]),
            float(point[1]),
            float(v * np.cos(heading)),
            float(v * np.sin(heading)),
        )

    def state_at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """``(position (2,) [m], velocity (2,) [m/s])`` at time ``t`` [s]."""
        return self.position_at(t), self.velocity_at(t)

    def outline_at(self, t: float) -> FloatArray:
        """The polygon ``(P, 2)`` [m] at time ``t``; only for polygon obstacles."""
        assert self.polygon is not None
        return self.polygon + self.position_at(t)

    @property
    def bounding_radius(self) -> float:
        """Radius [m] of a disc around the reference point that contains the shape."""
        if self.radius is not None:
            return self.radius
        assert self.polygon is not None
        return float(np.max(np.linalg.norm(self.polygon, axis=1)))


@dataclass(frozen=True)
class Snapshot:
    """World geometry at one instant: what the lidar and collision checks see.

    Attributes:
        time: The instant [s].
        circle_centers: ``(N, 2)`` [m], static and moving discs.
        circle_radii: ``(N,)`` [m].
        polygons: Static and moving polygons, each ``(M, 2)`` [m].
        grid: The occupancy grid, or ``None``.
        moving_circle_mask: ``(N,)`` which discs are moving obstacles.
        circle_velocities: ``(N, 2)`` [m/s] velocity of each disc (zero when static).
    """

    time: float
    circle_centers: FloatArray
    circle_radii: FloatArray
    polygons: tuple[FloatArray, ...]
    grid: OccupancyGrid | None
    moving_circle_mask: BoolArray
    circle_velocities: FloatArray

    @cached_property
    def edges(self) -> tuple[FloatArray, FloatArray]:
        """All polygon edges as ``(starts (E, 2), ends (E, 2))`` [m]."""
        if not self.polygons:
            return np.zeros((0, 2)), np.zeros((0, 2))
        a, b = zip(*(polygon_edges(p) for p in self.polygons), strict=True)
        return np.vstack(a), np.vstack(b)

    @cached_property
    def polygon_boxes(self) -> FloatArray:
        """``(P, 4)`` bounding box of each polygon, ``(xmin, ymin, xmax, ymax)`` [m]."""
        return _boxes(self.polygons)

    @cached_property
    def edge_owner(self) -> IntArray:
        """``(E,)`` index of the polygon each edge of :attr:`edges` belongs to."""
        return np.repeat(np.arange(len(self.polygons)), [len(p) for p in self.polygons])

    def with_moving_discs(
        self, centers: FloatArray, radii: FloatArray, velocities: FloatArray
    ) -> Snapshot:
        """This snapshot with more moving discs appended (people, say); the polygons and
        their cached edges are shared.

        Args:
            centers: ``(K, 2)`` [m].
            radii: ``(K,)`` [m].
            velocities: ``(K, 2)`` [m/s].
        """
        if len(radii) == 0:
            return self
        snap = replace(
            self,
            circle_centers=np.concatenate((self.circle_centers, centers)),
            circle_radii=np.concatenate((self.circle_radii, radii)),
            moving_circle_mask=np.concatenate(
                (self.moving_circle_mask, np.ones(len(radii), dtype=bool))
            ),
            circle_velocities=np.concatenate((self.circle_velocities, velocities)),
        )
        for name in _STATIC_CACHES:
            if name in self.__dict__:
                snap.__dict__[name] = self.__dict__[name]
        return snap


def _boxes(polygons: tuple[FloatArray, ...]) -> FloatArray:
    if not polygons:
        return np.zeros((0, 4))
    return np.array([[*p.min(axis=0), *p.max(axis=0)] for p in polygons], dtype=float)


_STATIC_CACHES = ("edges", "polygon_boxes", "edge_owner")  # a static world's, shared


@dataclass(frozen=True)
class World:
    """Everything in the robot's environment.

    Attributes:
        bounds: ``(xmin, ymin, xmax, ymax)`` [m]; leaving them ends an episode as a collision.
        circles: Static discs.
        polygons: Static polygons.
        moving: Moving obstacles.
        grid: An occupancy grid (a map_server map), or ``None``.
    """

    bounds: tuple[float, float, float, float]
    circles: tuple[CircleObstacle, ...] = ()
    polygons: tuple[PolygonObstacle, ...] = ()
    moving: tuple[MovingObstacle, ...] = ()
    grid: OccupancyGrid | None = None

    @cached_property
    def _static_circles(self) -> tuple[FloatArray, FloatArray]:
        if not self.circles:
            return np.zeros((0, 2)), np.zeros(0)
        c = np.array([o.center for o in self.circles], dtype=float)
        r = np.array([o.radius for o in self.circles], dtype=float)
        return c, r

    @cached_property
    def _static(self) -> Snapshot:
        centers, radii = self._static_circles
        snap = Snapshot(
            time=0.0,
            circle_centers=centers,
            circle_radii=radii,
            polygons=tuple(p.points for p in self.polygons),
            grid=self.grid,
            moving_circle_mask=np.zeros(len(radii), dtype=bool),
            circle_velocities=np.zeros((len(radii), 2)),
        )
        _ = snap.edges, snap.polygon_boxes, snap.edge_owner  # computed once, reused
        return snap

    @cached_property
    def _moving_parts(
        self,
    ) -> tuple[list[MovingObstacle], list[MovingObstacle], FloatArray, BoolArray]:
        """The moving discs and polygons, every disc's radius [m] and which discs move
        (the same at every instant; the arrays are read-only, shared by the snapshots)."""
        mov_c = [m for m in self.moving if m.radius is not None]
        mov_p = [m for m in self.moving if m.polygon is not None]
        mr = np.array([m.radius for m in mov_c], dtype=float)
        radii = np.concatenate([self._static.circle_radii, mr])
        mask = np.zeros(len(radii), dtype=bool)
        mask[len(self.circles) :] = True
        radii.setflags(write=False)
        mask.setflags(write=False)
        return mov_c, mov_p, radii, mask

    def snapshot(self, t: float) -> Snapshot:
        """The geometry at time ``t`` [s] (the static part is built once and shared)."""
        static = self._static
        if not self.moving:
            if t == 0.0:
                return static
            snap = replace(static, time=float(t))
            for name in _STATIC_CACHES:
                snap.__dict__[name] = static.__dict__[name]
            return snap
        centers, radii = static.circle_centers, static.circle_radii
        vel = static.circle_velocities
        mov_c, mov_p, radii, mask = self._moving_parts
        if mov_c:
            states = np.array([m._state_one(float(t)) for m in mov_c]).reshape(-1, 4)
            centers = np.concatenate((centers, states[:, :2]))
            vel = np.concatenate((vel, states[:, 2:]))
        moving_polys = tuple(m.outline_at(t) for m in mov_p)
        snap = Snapshot(
            time=float(t),
            circle_centers=centers,
            circle_radii=radii,
            polygons=static.polygons + moving_polys,
            grid=self.grid,
            moving_circle_mask=mask,
            circle_velocities=vel,
        )
        if moving_polys:
            a, b = zip(*(polygon_edges(p) for p in moving_polys), strict=True)
            sa, sb = static.edges
            snap.__dict__["edges"] = (np.vstack([sa, *a]), np.vstack([sb, *b]))
            snap.__dict__["polygon_boxes"] = np.vstack([static.polygon_boxes, _boxes(moving_polys)])
        else:
            for name in _STATIC_CACHES:
                snap.__dict__[name] = static.__dict__[name]
        return snap

    def static_snapshot(self) -> Snapshot:
        """The static part only (no moving obstacles): the robot's prior knowledge."""
        return self._static

    def in_bounds(self, points: FloatArray) -> BoolArray:
        """Whether points ``(..., 2)`` [m] lie inside :attr:`bounds`."""
        p = np.asarray(points, dtype=float)
        x0, y0, x1, y1 = self.bounds
        return np.asarray(
            (p[..., 0] >= x0) & (p[..., 0] <= x1) & (p[..., 1] >= y0) & (p[..., 1] <= y1)
        )
