"""A vectorised 2-D lidar: exact ray casting against discs, polygons and an occupancy grid.

The sensor is mounted on the robot at ``offset = (x, y, yaw)`` in the body frame and
casts ``beams`` rays spread over its field of view. Each beam returns the distance [m] to
the first obstacle it meets, or ``inf`` when there is none within ``range`` (the paper's
sensor: 5 m). All beams are cast at once; there is no Python loop over beams.

Ray casting is exact:

* discs and polygon edges analytically (:func:`~hinav.core.geometry.ray_circle_distance`,
  :func:`~hinav.core.geometry.ray_segment_distance`);
* occupancy-grid cells by a vectorised grid traversal: every crossing of a beam with a
  vertical or a horizontal grid line inside the range is computed in closed form, the cell
  the beam enters there is looked up, and the first occupied one gives the range. The range
  is the exact entry distance of the ray into that cell's square, up to floating-point
  round-off (below 1e-9 m for maps within a kilometre of the origin). Only a ray that
  passes within round-off of a cell corner may be attributed to either of the cells that
  meet there. Only :attr:`OccupancyGrid.occupied` cells block rays; unknown cells do not,
  and the outside of the grid is free.

A sensor inside an obstacle (in a disc, a polygon or an occupied cell) measures 0 on every
beam, which is below ``min_range``: it gets no returns, as a real lidar would.

Noise model: Gaussian range noise ``N(0, noise_std)`` on valid returns, clipped to
``[min_range, range]``, then each beam is dropped (``inf``) with probability ``dropout``.
All randomness comes from the generator passed to :meth:`Lidar.scan`: it draws ``beams``
standard normals when ``noise_std > 0``, then ``beams`` uniforms when ``dropout > 0``, so the
same generator state gives the same scan bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator

from hinav._types import BoolArray, FloatArray, IntArray
from hinav.config import Config, NonNegFloat, Pose2, PosFloat, PosInt, UnitFloat
from hinav.core.compiled import core_kernels
from hinav.core.geometry import (
    point_segment_distance,
    points_in_polygons,
    ray_circle_distance,
    ray_segment_distance,
    to_body,
    wrap_angle,
)
from hinav.core.world import OccupancyGrid, Snapshot

_TWO_PI = 2.0 * math.pi
_FULL_CIRCLE_TOL = 1e-9  # [rad] a fov this close to 2*pi is a full circle
_PARALLEL_TOL = 1e-12  # a direction component below this is treated as parallel to the axis


class LidarConfig(Config):
    """A planar scanning range finder."""

    range: PosFloat = Field(
        5.0, le=200.0, description="Maximum range [m] (<= 200); farther obstacles: no return."
    )
    min_range: NonNegFloat = Field(
        0.05, description="Minimum range [m]; nearer returns are invalid (inf)."
    )
    beams: PosInt = Field(360, le=10_000, description="Number of beams [-] (<= 10000).")
    fov: PosFloat = Field(
        _TWO_PI,
        le=_TWO_PI,
        description=(
            "Field of view [rad], in (0, 2*pi]; a full circle has no duplicate beam at "
            "+pi/-pi, a smaller fov spans -fov/2 to +fov/2 inclusive."
        ),
    )
    noise_std: NonNegFloat = Field(
        0.0, description="Standard deviation of the Gaussian range noise [m]."
    )
    dropout: UnitFloat = Field(
        0.0, description="Probability that a beam returns nothing [-], in [0, 1]."
    )
    offset: Pose2 = Field(
        (0.0, 0.0, 0.0),
        description="Mounting pose (x [m], y [m], yaw [rad]) of the sensor in the body frame.",
    )

    @model_validator(mode="after")
    def _check_ranges(self) -> LidarConfig:
        if not self.min_range < self.range:
            raise ValueError("min_range must be smaller than range [m]")
        return self

    @property
    def full_circle(self) -> bool:
        """Whether the beams cover the whole circle."""
        return self.fov >= _TWO_PI - _FULL_CIRCLE_TOL


def beam_angles(beams: int, fov: float) -> FloatArray:
    """Beam angles ``(beams,)`` [rad] in the sensor frame, increasing.

    A full circle (``fov`` = 2*pi) starts at -pi with step 2*pi/beams (the ROS convention:
    no duplicate beam at +pi; with an even count one beam looks straight ahead). A smaller
    fov spans ``-fov/2`` to ``+fov/2`` inclusive. A single beam looks straight ahead.

    Args:
        beams: Number of beams, >= 1.
        fov: Field of view [rad], in (0, 2*pi].

    Returns:
        ``(beams,)`` angles [rad].
    """
    if beams < 1:
        raise ValueError("beams must be >= 1")
    if beams == 1:
        return np.zeros(1)
    if fov >= _TWO_PI - _FULL_CIRCLE_TOL:
        return -math.pi + _TWO_PI * np.arange(beams) / beams
    return np.linspace(-0.5 * fov, 0.5 * fov, beams)


def _compose(pose: FloatArray, offset: FloatArray) -> FloatArray:
    """The world pose ``(3,)`` of a frame mounted at ``offset`` (body frame) on ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.array(
        [
            pose[0] + c * offset[0] - s * offset[1],
            pose[1] + s * offset[0] + c * offset[1],
            pose[2] + offset[2],
        ]
    )


def _readonly(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Scan:
    """One lidar scan.

    Attributes:
        time: Capture time [s].
        pose: ``(3,)`` robot pose (x [m], y [m], yaw [rad]) at capture.
        sensor_pose: ``(3,)`` world pose of the sensor at capture.
        angles: ``(B,)`` beam angles in the sensor frame [rad].
        ranges: ``(B,)`` measured ranges [m]; ``inf`` is "no return" (nothing within
            range, too close, or dropped).
        range_max: The sensor's maximum range [m].
        range_min: The sensor's minimum range [m].
    """

    time: float
    pose: FloatArray
    sensor_pose: FloatArray
    angles: FloatArray
    ranges: FloatArray
    range_max: float
    range_min: float = 0.0

    def __post_init__(self) -> None:
        pose = np.array(self.pose, dtype=float)
        sensor_pose = np.array(self.sensor_pose, dtype=float)
        angles = np.array(self.angles, dtype=float)
        ranges = np.array(self.ranges, dtype=float)
        if pose.shape != (3,) or sensor_pose.shape != (3,):
            raise ValueError("pose and sensor_pose must have shape (3,)")
        if angles.ndim != 1 or ranges.shape != angles.shape:
            raise ValueError(
                f"angles and ranges must be (B,) arrays, got {angles.shape} and {ranges.shape}"
            )
        for name, value in (
            ("pose", pose),
            ("sensor_pose", sensor_pose),
            ("angles", angles),
            ("ranges", ranges),
        ):
            object.__setattr__(self, name, _readonly(value))
        object.__setattr__(self, "time", float(self.time))
        object.__setattr__(self, "range_max", float(self.range_max))
        object.__setattr__(self, "range_min", float(self.range_min))

    @classmethod
    def from_arrays(
        cls,
        ranges: FloatArray,
        angles: FloatArray,
        *,
        pose: FloatArray,
        range_max: float,
        range_min: float = 0.0,
        offset: FloatArray | tuple[float, float, float] = (0.0, 0.0, 0.0),
        time: float = 0.0,
    ) -> Scan:
        """A scan from raw arrays, e.g. a ``sensor_msgs/LaserScan``.

        Ranges that are not finite (ROS uses nan and inf) or fall outside
        ``[range_min, range_max]`` become ``inf`` ("no return"), as REP 117 prescribes.

        Args:
            ranges: ``(B,)`` measured ranges [m].
            angles: ``(B,)`` beam angles in the sensor frame [rad]
                (for a LaserScan: ``angle_min + angle_increment * arange(B)``).
            pose: ``(3,)`` robot pose at capture.
            range_max: Maximum valid range [m].
            range_min: Minimum valid range [m].
            offset: ``(3,)`` sensor mounting pose in the body frame.
            time: Capture time [s].

        Returns:
            The scan.
        """
        r = np.array(ranges, dtype=float)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(r) & (r >= range_min) & (r <= range_max)
        r[~ok] = np.inf
        p = np.asarray(pose, dtype=float)
        return cls(
            time=time,
            pose=p,
            sensor_pose=_compose(p, np.asarray(offset, dtype=float)),
            angles=np.asarray(angles, dtype=float),
            ranges=r,
            range_max=range_max,
            range_min=range_min,
        )

    @property
    def valid(self) -> BoolArray:
        """``(B,)`` mask of beams with a return."""
        return np.asarray(np.isfinite(self.ranges))

    @property
    def world_angles(self) -> FloatArray:
        """``(B,)`` beam directions in the world frame [rad], wrapped to (-pi, pi]."""
        return wrap_angle(self.sensor_pose[2] + self.angles)

    def points_sensor(self) -> FloatArray:
        """``(P, 2)`` hit points [m] of the valid returns in the sensor frame."""
        ok = self.valid
        r, a = self.ranges[ok], self.angles[ok]
        return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)

    def points(self) -> FloatArray:
        """``(P, 2)`` hit points [m] of the valid returns in the world frame."""
        ok = self.valid
        r = self.ranges[ok]
        a = self.sensor_pose[2] + self.angles[ok]
        x = self.sensor_pose[0] + r * np.cos(a)
        y = self.sensor_pose[1] + r * np.sin(a)
        return np.stack([x, y], axis=-1)

    def points_body(self) -> FloatArray:
        """``(P, 2)`` hit points [m] of the valid returns in the robot's body frame."""
        return to_body(self.points(), self.pose)


class Lidar:
    """A simulated lidar; see the module docstring for the model.

    The beam directions are computed once. The instance also keeps the padded mask of the
    last occupancy grid it saw (by identity; grids are immutable) and reusable work
    buffers for the grid traversal, so one instance must not scan from several threads
    at once (create one per thread).

    Args:
        config: The sensor; defaults to :class:`LidarConfig` ``()``.
    """

    def __init__(self, config: LidarConfig | None = None) -> None:
        self.config = config if config is not None else LidarConfig()
        self.angles: FloatArray = _readonly(beam_angles(self.config.beams, self.config.fov))
        self._cos = np.cos(self.angles)
        self._sin = np.sin(self.angles)
        self._offset = np.asarray(self.config.offset, dtype=float)
        # The padded occupancy of the last grid seen, keyed by identity (grids are frozen).
        self._grid: OccupancyGrid | None = None
        self._padded: BoolArray = np.zeros(0, dtype=bool)
        self._work: tuple[FloatArray, FloatArray, IntArray, BoolArray] | None = None

    @property
    def beams(self) -> int:
        return self.config.beams

    def sensor_pose(self, pose: FloatArray) -> FloatArray:
        """World pose ``(3,)`` of the sensor when the robot is at ``pose`` ``(3,)``."""
        return _compose(np.asarray(pose, dtype=float), self._offset)

    def directions(self, sensor_yaw: float) -> FloatArray:
        """``(B, 2)`` unit beam directions in the world frame for a sensor heading [rad]."""
        c, s = math.cos(sensor_yaw), math.sin(sensor_yaw)
        return np.stack([c * self._cos - s * self._sin, s * self._cos + c * self._sin], axis=-1)

    def cast(self, snapshot: Snapshot, sensor_pose: FloatArray) -> FloatArray:
        """Noise-free distances ``(B,)`` [m] to the first obstacle along each beam.

        Args:
            snapshot: The world geometry.
            sensor_pose: ``(3,)`` world pose of the sensor.

        Returns:
            ``(B,)`` exact distances [m]; ``inf`` when nothing is within ``range``; 0 on
            every beam when the sensor is inside an obstacle. ``min_range`` is not applied.
        """
        sp = np.asarray(sensor_pose, dtype=float)
        origin = sp[:2]
        max_range = self.config.range
        dirs = self.directions(float(sp[2]))
        best = np.full(len(dirs), np.inf)

        centers, radii = snapshot.circle_centers, snapshot.circle_radii
        if len(radii):
            near = np.linalg.norm(centers - origin, axis=1) - radii <= max_range
            if np.any(near):
                d = ray_circle_distance(origin, dirs, centers[near], radii[near])
                best = np.minimum(best, d.min(axis=1))

        if snapshot.polygons and (kernels := core_kernels()) is not None:
            starts, ends = snapshot.edges
            inside = kernels.cast_polygons(
                float(origin[0]),
                float(origin[1]),
                dirs,
                starts,
                ends,
                snapshot.edge_owner,
                len(snapshot.polygons),
                float(max_range),
                best,
            )
            if inside:
                return np.zeros(len(dirs))
        elif snapshot.polygons:
            starts, ends = snapshot.edges
            if np.any(points_in_polygons(origin, snapshot.polygons, (starts, ends))):
                return np.zeros(len(dirs))
            near = point_segment_distance(origin, starts, ends) <= max_range
            if np.any(near):
                d = ray_segment_distance(origin, dirs, starts[near], ends[near])
                best = np.minimum(best, d.min(axis=1))

        if snapshot.grid is not None:
            # When every beam already hits something, the grid only matters up to the
            # farthest of those hits: fewer grid lines to cross.
            reach = min(max_range, float(best.max()))
            best = np.minimum(best, self._cast_grid(snapshot.grid, origin, dirs, reach))

        best[best > max_range] = np.inf
        return best

    def scan(
        self,
        snapshot: Snapshot,
        pose: FloatArray,
        rng: np.random.Generator | None = None,
        time: float | None = None,
    ) -> Scan:
        """Take a scan.

        Args:
            snapshot: The world geometry (moving obstacles where they are at its time).
            pose: ``(3,)`` robot pose (x [m], y [m], yaw [rad]).
            rng: The source of all randomness; may be ``None`` only when the sensor is
                noise-free (``noise_std == 0`` and ``dropout == 0``).
            time: Capture time [s]; defaults to ``snapshot.time``.

        Returns:
            The scan, ranges ``inf`` where there is no return.

        Raises:
            ValueError: ``rng`` is ``None`` but the sensor is noisy.
        """
        cfg = self.config
        noisy = cfg.noise_std > 0 or cfg.dropout > 0
        if noisy and rng is None:
            raise ValueError("a noisy lidar needs a np.random.Generator")
        p = np.asarray(pose, dtype=float)
        sp = self.sensor_pose(p)
        ranges = self.cast(snapshot, sp)
        ranges[ranges < cfg.min_range] = np.inf
        if rng is not None and cfg.noise_std > 0:
            noise = rng.standard_normal(len(ranges)) * cfg.noise_std
            ok = np.isfinite(ranges)
            ranges[ok] = np.clip(ranges[ok] + noise[ok], cfg.min_range, cfg.range)
        if rng is not None and cfg.dropout > 0:
            ranges[rng.random(len(ranges)) < cfg.dropout] = np.inf
        return Scan(
            time=snapshot.time if time is None else time,
            pose=p,
            sensor_pose=sp,
            angles=self.angles,
            ranges=ranges,
            range_max=cfg.range,
            range_min=cfg.min_range,
        )

    # ------------------------------------------------------------------ occupancy grid

    def _padded_occupancy(self, grid: OccupancyGrid) -> BoolArray:
        """The grid's obstacle mask with a free border of one cell, flattened."""
        if self._grid is not grid:
            self._padded = np.pad(grid.occupied, 1, constant_values=False).ravel()
            self._grid = grid
        return self._padded

    def _workspace(self, nb: int, n: int) -> tuple[FloatArray, FloatArray, IntArray, BoolArray]:
        """Reusable ``(B, n)`` buffers for the grid traversal."""
        if self._work is None or self._work[0].shape != (nb, n):
            self._work = (
                np.empty((nb, n)),
                np.empty((nb, n)),
                np.empty((nb, n), dtype=np.intp),
                np.empty((nb, n), dtype=bool),
            )
        return self._work

    def _cast_grid(
        self, grid: OccupancyGrid, origin: FloatArray, dirs: FloatArray, max_range: float
    ) -> FloatArray:
        """Exact distances ``(B,)`` [m] to the first occupied cell along each beam (or inf).

        Works in cell units on the grid padded with one free cell on each side, so that
        every lookup is in bounds after clipping: a point outside the grid clips onto the
        free border. For each axis, the ``n`` grid lines a beam can cross within range are
        crossed at ``s = s0 + k / |d|`` (``k = 0 .. n-1``); the cell entered there has the
        crossed line's index on this axis and ``floor`` of the other coordinate. The first
        occupied entered cell over both axes is the hit, and its ``s`` the entry distance.
        """
        res = grid.resolution
        h, w = grid.shape
        u = (origin[0] - grid.origin[0]) / res + 1.0  # padded cell coordinates
        v = (origin[1] - grid.origin[1]) / res + 1.0
        s_max = max_range / res
        nb = len(dirs)

        # Nothing occupied within range: skip the traversal.
        c_lo, c_hi = max(math.floor(u - s_max) - 1, 0), min(math.floor(u + s_max), w)
        r_lo, r_hi = max(math.floor(v - s_max) - 1, 0), min(math.floor(v + s_max), h)
        if c_lo >= c_hi or r_lo >= r_hi or not grid.occupied[r_lo:r_hi, c_lo:c_hi].any():
            return np.full(nb, np.inf)
        occ = self._padded_occupancy(grid)
        stride = w + 2
        cu, cv = math.floor(u), math.floor(v)
        if 1 <= cu <= w and 1 <= cv <= h and occ[cv * stride + cu]:
            return np.zeros(nb)

        n = math.ceil(s_max) + 1
        kf = np.arange(n, dtype=float)
        other, line, idx, hit = self._workspace(nb, n)
        far = 2.0 * s_max + 2.0  # beyond range: "never crosses"
        best = np.full(nb, np.inf)
        rows = np.arange(nb)
        # axis 0: vertical lines (the entered column is known, the row is looked up);
        # axis 1: horizontal lines (the other way round). In-place arithmetic on reused
        # buffers: the (B, n) temporaries are large enough that allocating them dominates.
        for axis, p_line, p_other, n_line, n_other, st_line, st_other in (
            (0, u, v, w, h, 1, stride),
            (1, v, u, h, w, stride, 1),
        ):
            d = dirs[:, axis]
            e = dirs[:, 1 - axis]
            base = math.floor(p_line)
            pos = d > 0
            moving = np.abs(d) > _PARALLEL_TOL
            inv = np.where(moving, 1.0 / np.where(moving, np.abs(d), 1.0), 0.0)
            gap = np.where(pos, base + 1 - p_line, p_line - base)  # to the first line [cells]
            s0 = np.where(moving, gap * inv, far)  # first crossing [cells]
            # other coordinate at the k-th crossing: p_other + (s0 + k * inv) * e
            np.multiply((inv * e)[:, None], kf[None, :], out=other)
            other += (p_other + s0 * e)[:, None]
            np.clip(other, 0.0, n_other + 1.0, out=other)
            np.floor(other, out=other)
            other *= st_other
            # index along this axis of the cell entered at the k-th crossing
            step = np.where(pos, float(st_line), -float(st_line))
            np.multiply(step[:, None], kf[None, :], out=line)
            line += (np.where(pos, base + 1.0, base - 1.0) * st_line)[:, None]
            np.clip(line, 0.0, (n_line + 1.0) * st_line, out=line)
            other += line
            np.copyto(idx, other, casting="unsafe")
            np.take(occ, idx, out=hit)
            j = hit.argmax(axis=1)
            found = hit[rows, j]
            best = np.minimum(best, np.where(found, s0 + j * inv, np.inf))
        out = best * res
        out[out > max_range] = np.inf
        return out
