"""What the planners know about obstacles: the latest scan plus the prior map.

Obstacles that are not in the prior map are known only through the lidar scan, as on the
paper's robot. :class:`ObstacleView` holds the scan's hit points in the world frame (with
a KD-tree for exact nearest-point queries) and, when the scenario has a map the robot
knows, that map's distance field.

:class:`ClearanceField` is the fast structure the DWA queries for thousands of trajectory
points per cycle: a local square grid around a centre, in which each cell stores the index
of the nearest scan point (an exact Euclidean distance transform with indices over the
cells holding points). A query looks up its cell, takes that cell's nearest scan point and
returns the *exact* Euclidean distance to that point. The point found is the nearest one to
the cell's centre, so the distance can exceed the true nearest-point distance only when two
points are almost equally near; the error is below one cell diagonal (0.07 m at the default
0.05 m cells) and in practice millimetres. Queries outside the local grid, and those the
grid puts near the collision threshold (``exact_below``), are answered exactly: by the
KD-tree in the numpy code; in the compiled kernels of :mod:`hinav.planning.kernels`,
from a short list of candidate points per cell, found on the cell's first exact query
(from the grid's buckets of points by cell) and kept with the field, for a field built
for many evaluations (``cache``). Both compute
``sqrt(dx * dx + dy * dy)`` to the nearest point, so they agree to the last bit. The prior
map's distance field is queried directly (bilinear).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from scipy.ndimage import distance_transform_edt
from scipy.spatial import cKDTree

from hinav._types import FloatArray
from hinav.core.compiled import core_kernels
from hinav.core.distance import DistanceField
from hinav.core.lidar import Scan
from hinav.planning import backend

EXHAUSTIVE_PAIRS = 200_000
"""With the compiled kernels, :meth:`ObstacleView.nearest` compares every query with
every point up to this many pairs (a few per-cycle path checks: cheaper than building a
KD-tree), and queries the KD-tree beyond."""


@dataclass(frozen=True)
class ObstacleView:
    """The obstacles known at one instant.

    Attributes:
        points: ``(P, 2)`` scan hit points in the world frame [m].
        prior: Distance field of the known map, or ``None``.
        time: When the scan was taken [s].
        origin: ``(2,)`` sensor position [m] (for visibility reasoning).
    """

    points: FloatArray
    prior: DistanceField | None = None
    time: float = 0.0
    origin: FloatArray | None = None

    @classmethod
    def from_scan(cls, scan: Scan, prior: DistanceField | None = None) -> ObstacleView:
        return cls(
            points=np.ascontiguousarray(scan.points(), dtype=float),
            prior=prior,
            time=scan.time,
            origin=np.asarray(scan.sensor_pose[:2], dtype=float),
        )

    @cached_property
    def tree(self) -> cKDTree | None:
        return cKDTree(self.points) if len(self.points) else None

    def nearest(self, positions: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Exact distance [m] to, and position of, the nearest known obstacle point.

        Only scan points are returned as positions; where the prior map is nearer, the
        position is ``nan``.

        Args:
            positions: ``(..., 2)`` [m].

        Returns:
            ``(distances (...), nearest points (..., 2))``.
        """
        q = np.asarray(positions, dtype=float)
        shape = q.shape[:-1]
        flat = q.reshape(-1, 2)
        n_pts = len(self.points)
        kernels = core_kernels() if 0 < len(flat) * n_pts <= EXHAUSTIVE_PAIRS else None
        if kernels is not None:  # the same answers as the KD-tree, without building it
            pts = np.asarray(self.points, dtype=float)
            d, idx = kernels.nearest_points(np.ascontiguousarray(flat), pts)
            near = self.points[idx]
        elif self.tree is not None:
            d, idx = self.tree.query(flat)
            near = self.points[np.minimum(idx, len(self.points) - 1)]
        else:
            d = np.full(len(flat), np.inf)
            near = np.full((len(flat), 2), np.nan)
        if self.prior is not None and self.prior.has_obstacles:
            dp = self.prior.query(flat)
            closer = dp < d
            d = np.where(closer, dp, d)
            near = np.where(closer[:, None], np.nan, near)
        return d.reshape(shape), near.reshape(*shape, 2)

    def distance(self, positions: FloatArray) -> FloatArray:
        """Exact distance [m] from positions ``(..., 2)`` to the nearest known obstacle."""
        return self.nearest(positions)[0]

    def visible(self, targets: FloatArray, tolerance: float = 0.1) -> np.ndarray:
        """Whether the sensor sees each target ``(N, 2)`` [m]: no scan point lies within
        ``tolerance`` [m] of the line of sight before it. Without an origin: all visible."""
        t = np.asarray(targets, dtype=float).reshape(-1, 2)
        if self.origin is None or len(self.points) == 0 or len(t) == 0:
            return np.ones(len(t), dtype=bool)
        from hinav.core.geometry import point_segment_distance

        o = self.origin
        d = point_segment_distance(self.points[None, :, :], o[None, None, :], t[:, None, :])
        nearer = np.linalg.norm(self.points - o, axis=1)[None, :] < (
            np.linalg.norm(t - o, axis=1)[:, None] - tolerance
        )
        return np.asarray(~np.any((d < tolerance) & nearer, axis=1))

    def field(
        self, center: FloatArray, half_size: float, resolution: float = 0.05, cache: bool = False
    ) -> ClearanceField:
        """A :class:`ClearanceField` of this view around ``center`` ``(2,)`` [m] (``cache``:
        keep per-cell candidate lists, for a field queried over many DWA evaluations)."""
        return ClearanceField(
            self, np.asarray(center, dtype=float)[:2], half_size, resolution, cache=cache
        )


MAX_FIELD_CELLS = 2000
"""Cells per side of the largest local grid; a larger one is not built (the KD-tree
answers every query exactly instead)."""


CACHE_CELLS = 1_000_000
"""Largest local grid (cells) whose exact queries are cached per cell (the compiled
kernels); a larger one searches its buckets on every exact query."""

CACHE_POINTS = 1 << 18
"""Candidate points the per-cell cache of the exact search holds (4 MiB of positions,
reserved, touched only as it fills); when full, exact queries search the buckets."""


def _exact_cache(n: int | None) -> tuple[Any, ...]:
    """The empty cache of the compiled exact search for an ``n x n`` grid (see
    :mod:`hinav.planning.kernels`): per cell its start (``-1``: not computed) and length
    in a pool of candidate positions [m], and the pool's fill level; ``n = None`` (no
    cache), empty arrays."""
    if n is None or n * n > CACHE_CELLS:
        none = np.empty(0, dtype=np.int64)
        return (none, none, np.empty(0), np.empty(0), np.zeros(1, dtype=np.int64))
    return (
        np.full(n * n, -1, dtype=np.int64),
        np.zeros(n * n, dtype=np.int64),
        np.empty(CACHE_POINTS),
        np.empty(CACHE_POINTS),
        np.zeros(1, dtype=np.int64),
    )


class ClearanceField:
    """Fast distance-to-nearest-obstacle queries in a square around a centre.

    Args:
        view: The known obstacles.
        center: ``(2,)`` centre of the local grid [m].
        half_size: Half the side of the local grid [m].
        resolution: Cell size [m].
        cache: Keep the exact search's per-cell candidate lists (compiled kernels): worth
            it for a field queried over many DWA evaluations (a local path's generation),
            not for one cycle's.
    """

    def __init__(
        self,
        view: ObstacleView,
        center: FloatArray,
        half_size: float,
        resolution: float = 0.05,
        *,
        cache: bool = False,
    ) -> None:
        self.view = view
        self.resolution = float(resolution)
        n = max(int(np.ceil(min(2.0 * half_size / resolution, MAX_FIELD_CELLS))), 1)
        self.size = n
        self.origin = np.asarray(center, dtype=float) - 0.5 * n * resolution
        pts = view.points
        self._grid = False
        self._kernel_args: tuple[Any, ...] | None = None
        if len(pts) and 2.0 * half_size / resolution <= MAX_FIELD_CELLS:
            ij = np.floor((pts - self.origin) / resolution).astype(np.int64)
            inside = np.all((ij >= 0) & (ij < n), axis=1)
            if np.any(inside):
                cells = ij[inside]
                point_ids = np.nonzero(inside)[0]
                owner = np.full((n, n), -1, dtype=np.int64)
                owner[cells[:, 1], cells[:, 0]] = point_ids
                free = owner < 0
                ri, ci = distance_transform_edt(free, return_distances=False, return_indices=True)
                kernels = backend.kernels()
                if kernels is not None:
                    built = kernels.build_field(owner, ri, ci, pts, ij, inside)
                    self._near_x, self._near_y = built[0], built[1]
                    self._kernel_args = (
                        *(float(self.origin[0]), float(self.origin[1]), 1.0 / resolution),
                        *(self.resolution, n, built[0], built[1], not bool(np.all(inside))),
                        *(self.error_bound, *built[2:]),
                        *_exact_cache(n if cache else None),
                    )
                else:
                    near = pts[owner[ri, ci].ravel()]
                    self._near_x = np.ascontiguousarray(near[:, 0])
                    self._near_y = np.ascontiguousarray(near[:, 1])
                self._grid = True
        self._has_outside = len(pts) > 0 and (not self._grid or not np.all(inside))

    def kernel_args(self) -> tuple[Any, ...] | None:
        """The field as the compiled kernels read it (see :mod:`hinav.planning.kernels`),
        or ``None`` when there is no local grid (every query goes to the KD-tree) or the
        field was built with the kernels switched off."""
        return self._kernel_args

    @property
    def error_bound(self) -> float:
        """Largest overestimate [m] of a grid answer: ``2 sqrt(2) resolution``."""
        return float(2.0 * np.sqrt(2.0) * self.resolution)

    def distance(self, positions: FloatArray, exact_below: float | None = None) -> FloatArray:
        """Distance [m] from positions ``(..., 2)`` to the nearest known obstacle.

        Args:
            positions: ``(..., 2)`` [m].
            exact_below: Distances that the grid puts below ``exact_below +``
                :attr:`error_bound` are recomputed exactly with the KD-tree, so every
                distance below ``exact_below`` [m] is exact (use the collision threshold).
                Larger ones are grid answers (see the module docstring) capped at the
                distance to the grid's edge when scan points lie outside it (a lower
                bound there). ``None``: every distance exact.
        """
        q = np.asarray(positions, dtype=float)
        shape = q.shape[:-1]
        flat = q.reshape(-1, 2)
        kernels = backend.kernels()
        args = self._kernel_args if kernels is not None else None
        # the KD-tree is faster for many all-exact queries (the answers are the same)
        few = len(flat) < 64
        if kernels is not None and args is not None and (exact_below is not None or few):
            prior = self.view.prior
            has_prior = prior is not None and prior.has_obstacles
            prior_d = prior.query(flat) if prior is not None and has_prior else np.empty(0)
            limit = np.inf if exact_below is None else float(exact_below)
            q = np.ascontiguousarray(flat, dtype=float)
            return np.asarray(kernels.field_distance(q, limit, args, prior_d).reshape(shape))
        tree = self.view.tree
        if not self._grid or exact_below is None:
            d = tree.query(flat)[0] if tree is not None else np.full(len(flat), np.inf)
        else:
            n = self.size
            inv = 1.0 / self.resolution
            x = flat[:, 0]
            y = flat[:, 1]
            fx = (x - self.origin[0]) * inv
            fy = (y - self.origin[1]) * inv
            inside = (fx >= 0.0) & (fx < n) & (fy >= 0.0) & (fy < n)
            ix = np.clip(fx, 0, n - 1).astype(np.int64)
            iy = np.clip(fy, 0, n - 1).astype(np.int64)
            cell = iy * n + ix
            dx = x - self._near_x[cell]
            dy = y - self._near_y[cell]
            d = np.sqrt(dx * dx + dy * dy)
            if self._has_outside:
                edge = self.resolution * np.minimum(np.minimum(fx, fy), np.minimum(n - fx, n - fy))
                d = np.minimum(d, np.maximum(edge, 0.0))
            refine = ~inside | (d < exact_below + self.error_bound)
            if np.any(refine) and tree is not None:
                d[refine] = tree.query(flat[refine])[0]
        prior = self.view.prior
        if prior is not None and prior.has_obstacles:
            d = np.minimum(d, prior.query(flat))
        return np.asarray(d.reshape(shape))
