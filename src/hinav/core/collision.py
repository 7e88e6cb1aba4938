"""Exact collision and clearance tests of a robot footprint against the world.

The footprint (:class:`~hinav.core.models.Footprint`, a disc or a simple polygon in the
body frame) is placed at a pose ``(x, y, yaw)`` and tested against every obstacle of a
:class:`~hinav.core.world.Snapshot`: discs, simple polygons and the occupied cells of the
occupancy grid, each cell being the closed axis-aligned square of side ``resolution``.

All tests are exact (up to floating-point round-off), not sampled:

* disc obstacle: ``dist(centre, footprint) - radius``;
* polygon obstacle: 0 when the outlines cross or one contains the other, otherwise the
  smallest vertex-to-edge distance taken both ways (the distance between two disjoint
  polygons is always attained at a vertex of one of them);
* grid cell: the same for the cell's square, searching only the cells that can be near
  the footprint (its bounding box grown by the distance of interest).

Clearances are distances [m] between the footprint's outline and the obstacles, clipped
at 0: overlapping and touching both give 0 (never a negative depth). A footprint collides
when its clearance is at most :data:`CONTACT_TOLERANCE`, so touching counts as a
collision even after round-off.

:func:`points_clearance` is the planners' entry point: the clearance of many poses
(rollouts ``(K, T, 3)``) from a set of obstacle points (lidar hits), through a KD-tree.
"""

from __future__ import annotations

import math
from dataclasses import replace
from types import ModuleType

import numpy as np
from scipy.spatial import cKDTree

from hinav._types import BoolArray, FloatArray, IntArray
from hinav.core.compiled import core_kernels
from hinav.core.geometry import (
    point_segment_distance,
    points_in_polygons,
    segments_intersect,
    to_world,
    wrap_angle,
)
from hinav.core.models import Footprint
from hinav.core.world import OccupancyGrid, Snapshot

CONTACT_TOLERANCE = 1e-9
"""Clearance [m] at or below which a footprint is in contact (touching counts)."""

_FIRST_WINDOW_CELLS = 4.0  # first grid search reaches this many cells beyond the footprint
_KNN_FIRST = 16  # neighbours fetched per pose in the first KD-tree round


# --------------------------------------------------------------------------- helpers


def _as_poses(poses: FloatArray) -> FloatArray:
    """``(N, 3)`` float poses from ``(3,)`` or ``(N, 3)``."""
    p = np.asarray(poses, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (3,) or (N, 3), got {np.shape(poses)}")
    return p


def _to_body(
    px: FloatArray, py: FloatArray, x: FloatArray, y: FloatArray, c: FloatArray, s: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """World points ``(px, py)`` into the body frames ``(x, y, cos yaw, sin yaw)`` (broadcast)."""
    rx = px - x
    ry = py - y
    return c * rx + s * ry, c * ry - s * rx


def _outlines(polygon: FloatArray, poses: FloatArray) -> FloatArray:
    """World outlines ``(N, M, 2)`` [m] of a body-frame polygon ``(M, 2)`` at poses ``(N, 3)``."""
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    x = poses[:, 0, None] + c * polygon[None, :, 0] - s * polygon[None, :, 1]
    y = poses[:, 1, None] + s * polygon[None, :, 0] + c * polygon[None, :, 1]
    return np.stack([x, y], axis=-1)


def _signed_distance(px: FloatArray, py: FloatArray, polygon: FloatArray) -> FloatArray:
    """Signed distance [m] of points (any shape) to one polygon ``(M, 2)``; < 0 inside.

    Loops over the polygon's few edges, never over points, so the temporaries stay the
    size of ``px``.
    """
    d2 = np.full(np.shape(px), np.inf)
    inside = np.zeros(np.shape(px), dtype=bool)
    ends = np.roll(polygon, -1, axis=0)
    for (ax, ay), (bx, by) in zip(polygon.tolist(), ends.tolist(), strict=True):
        ex, ey = bx - ax, by - ay
        wx, wy = px - ax, py - ay
        t = np.clip((wx * ex + wy * ey) / max(ex * ex + ey * ey, 1e-300), 0.0, 1.0)
        dx, dy = wx - t * ex, wy - t * ey
        np.minimum(d2, dx * dx + dy * dy, out=d2)
        if ay != by:
            straddles = (ay > py) != (by > py)
            inside ^= straddles & (px < ax + (py - ay) * ex / ey)
    d = np.sqrt(d2)
    return np.asarray(np.where(inside, -d, d), dtype=float)


def _box_distance(
    px: FloatArray, py: FloatArray, cx: FloatArray, cy: FloatArray, half: float
) -> FloatArray:
    """Distance [m] from points to closed axis-aligned squares (centre, half side), broadcast."""
    dx = np.maximum(np.abs(px - cx) - half, 0.0)
    dy = np.maximum(np.abs(py - cy) - half, 0.0)
    return np.hypot(dx, dy)


def _segment_box_overlap(
    a: FloatArray, b: FloatArray, cx: FloatArray, cy: FloatArray, half: float
) -> BoolArray:
    """Whether segments ``a-b`` (``(..., 2)``) meet closed squares (centre, half side).

    Separating-axis test on the square's two normals and the segment's normal; exact for
    a segment against a convex box, touching counts.
    """
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    x_ok = (np.minimum(ax, bx) <= cx + half) & (np.maximum(ax, bx) >= cx - half)
    y_ok = (np.minimum(ay, by) <= cy + half) & (np.maximum(ay, by) >= cy - half)
    nx, ny = ay - by, bx - ax
    line_ok = np.abs(nx * (cx - ax) + ny * (cy - ay)) <= half * (np.abs(nx) + np.abs(ny))
    return np.asarray(x_ok & y_ok & line_ok)


# --------------------------------------------------------------------------- per obstacle kind


def _circles_clearance(
    footprint: Footprint, poses: FloatArray, centers: FloatArray, radii: FloatArray
) -> FloatArray:
    """``(N,)`` clearance [m] of the footprint at poses ``(N, 3)`` from discs."""
    if len(radii) == 0:
        return np.full(len(poses), np.inf)
    x, y = poses[:, 0, None], poses[:, 1, None]
    if footprint.radius is not None:
        d = np.hypot(centers[None, :, 0] - x, centers[None, :, 1] - y) - footprint.radius
    else:
        assert footprint.polygon is not None
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        bx, by = _to_body(centers[None, :, 0], centers[None, :, 1], x, y, c, s)
        d = _signed_distance(bx, by, footprint.polygon)
    return np.asarray(np.maximum((d - radii[None, :]).min(axis=1), 0.0))


def _polygons_clearance(footprint: Footprint, poses: FloatArray, snapshot: Snapshot) -> FloatArray:
    """``(N,)`` clearance [m] of the footprint at poses ``(N, 3)`` from the polygons."""
    polygons = snapshot.polygons
    if not polygons:
        return np.full(len(poses), np.inf)
    starts, ends = snapshot.edges
    xy = poses[:, :2]
    if footprint.radius is not None:
        d = point_segment_distance(xy[:, None, :], starts, ends).min(axis=1) - footprint.radius
        inside = points_in_polygons(xy, polygons, (starts, ends)).any(axis=-1)
        return np.asarray(np.where(inside, 0.0, np.maximum(d, 0.0)))
    assert footprint.polygon is not None
    outline = _outlines(footprint.polygon, poses)  # (N, M, 2)
    following = np.roll(outline, -1, axis=1)
    # footprint vertices to obstacle edges
    d_fv = point_segment_distance(outline[:, :, None, :], starts, ends).min(axis=(1, 2))
    # obstacle vertices to the footprint (body frame: one fixed polygon)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    bx, by = _to_body(starts[None, :, 0], starts[None, :, 1], xy[:, 0, None], xy[:, 1, None], c, s)
    sd = _signed_distance(bx, by, footprint.polygon)  # (N, E)
    d_ov = np.abs(sd).min(axis=1)
    obstacle_inside = (sd < 0).any(axis=1)
    footprint_inside = points_in_polygons(outline[:, 0, :], polygons, (starts, ends)).any(axis=-1)
    crossing = segments_intersect(
        outline[:, :, None, :], following[:, :, None, :], starts, ends
    ).any(axis=(1, 2))
    overlap = crossing | obstacle_inside | footprint_inside
    return np.asarray(np.where(overlap, 0.0, np.minimum(d_fv, d_ov)))


def _grid_window(grid: OccupancyGrid, lo: FloatArray, hi: FloatArray) -> tuple[IntArray, IntArray]:
    """Rows and columns of the occupied cells whose squares meet the box ``[lo, hi]``."""
    h, w = grid.shape
    res = grid.resolution
    x0, y0 = grid.origin
    c0 = max(math.floor((lo[0] - x0) / res), 0)
    c1 = min(math.floor((hi[0] - x0) / res) + 1, w)
    r0 = max(math.floor((lo[1] - y0) / res), 0)
    r1 = min(math.floor((hi[1] - y0) / res) + 1, h)
    if c0 >= c1 or r0 >= r1:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    rows, cols = np.nonzero(grid.occupied[r0:r1, c0:c1])
    return rows.astype(np.int64) + r0, cols.astype(np.int64) + c0


def _grid_clearance_within(
    footprint: Footprint, poses: FloatArray, grid: OccupancyGrid, reach: float
) -> FloatArray:
    """``(N,)`` clearance [m] from occupied cells; exact where it is <= ``reach``.

    Where no cell is within ``reach`` the value is larger than ``reach`` (possibly inf).
    """
    n = len(poses)
    rc = footprint.circumscribed_radius
    xy = poses[:, :2]
    if math.isinf(reach):
        x0, y0, x1, y1 = grid.extent
        lo, hi = np.array([x0, y0]), np.array([x1, y1])
    else:
        lo, hi = xy.min(axis=0) - rc - reach, xy.max(axis=0) + rc + reach
    rows, cols = _grid_window(grid, lo, hi)
    if len(rows) == 0:
        return np.full(n, np.inf)
    half = 0.5 * grid.resolution
    centres = grid.cell_centers(rows, cols)
    cx, cy = centres[:, 0], centres[:, 1]
    # distance from each pose's origin to each square: exact for discs, a bound otherwise
    d_origin = _box_distance(xy[:, 0, None], xy[:, 1, None], cx[None, :], cy[None, :], half)
    if footprint.radius is not None:
        return np.asarray(np.maximum(d_origin.min(axis=1) - footprint.radius, 0.0))
    assert footprint.polygon is not None
    pose_idx, cell_idx = np.nonzero(d_origin - rc <= reach)
    if len(pose_idx) == 0:
        return np.full(n, np.inf)
    outline = _outlines(footprint.polygon, poses)[pose_idx]  # (Q, M, 2), one per pair
    following = np.roll(outline, -1, axis=1)
    qx, qy = cx[cell_idx, None], cy[cell_idx, None]  # (Q, 1)
    # footprint vertices to the square
    d_fv = _box_distance(outline[..., 0], outline[..., 1], qx, qy, half).min(axis=1)
    # square corners to the footprint (body frame)
    kx = qx + half * np.array([-1.0, 1.0, 1.0, -1.0])
    ky = qy + half * np.array([-1.0, -1.0, 1.0, 1.0])
    q = poses[pose_idx]
    c, s = np.cos(q[:, 2])[:, None], np.sin(q[:, 2])[:, None]
    bx, by = _to_body(kx, ky, q[:, 0, None], q[:, 1, None], c, s)
    sd = _signed_distance(bx, by, footprint.polygon)  # (Q, 4)
    d_corner = np.abs(sd).min(axis=1)
    overlap = (sd < 0).any(axis=1) | _segment_box_overlap(outline, following, qx, qy, half).any(
        axis=1
    )
    d_pair = np.where(overlap, 0.0, np.minimum(d_fv, d_corner))
    out = np.full(n, np.inf)
    np.minimum.at(out, pose_idx, d_pair)
    return out


def _grid_clearance(
    footprint: Footprint, poses: FloatArray, grid: OccupancyGrid, limit: float
) -> FloatArray:
    """``(N,)`` clearance [m] from occupied cells; exact where it is <= ``limit``.

    Searches a window that grows fourfold from a few cells around the footprint until
    every pose has found a cell within it, the window reaches ``limit``, or it covers the
    whole grid (a loop over a few window sizes, not over cells or poses).
    """
    rc = footprint.circumscribed_radius
    x0, y0, x1, y1 = grid.extent
    xy = poses[:, :2]
    reach = min(_FIRST_WINDOW_CELLS * grid.resolution, limit)
    while True:
        lo, hi = xy.min(axis=0) - rc - reach, xy.max(axis=0) + rc + reach
        if lo[0] <= x0 and lo[1] <= y0 and hi[0] >= x1 and hi[1] >= y1:
            reach = math.inf  # the window holds every cell: one last, complete pass
        d = _grid_clearance_within(footprint, poses, grid, reach)
        if np.all(d <= reach) or reach >= limit:
            return d
        reach = min(4.0 * reach, limit)


def _collisions(footprint: Footprint, poses: FloatArray, snapshot: Snapshot) -> BoolArray:
    """``(N,)`` whether the footprint at each pose ``(N, 3)`` touches or overlaps anything."""
    tol = CONTACT_TOLERANCE
    hit = _circles_clearance(footprint, poses, snapshot.circle_centers, snapshot.circle_radii)
    hit = np.minimum(hit, _polygons_clearance(footprint, poses, snapshot))
    if snapshot.grid is not None:
        hit = np.minimum(hit, _grid_clearance_within(footprint, poses, snapshot.grid, tol))
    return np.asarray(hit <= tol)


# --------------------------------------------------------------------------- public API


def footprint_collides(footprint: Footprint, pose: FloatArray, snapshot: Snapshot) -> bool:
    """Whether the footprint at ``pose`` touches or overlaps any obstacle.

    Args:
        footprint: The robot's outline (body frame).
        pose: ``(3,)`` pose (x [m], y [m], yaw [rad]).
        snapshot: Discs, polygons and occupancy grid (only cells in the footprint's
            bounding box are examined).

    Returns:
        True when the clearance is at most :data:`CONTACT_TOLERANCE`.
    """
    poses = _as_poses(pose)
    if footprint.radius is not None and (kernels := core_kernels()) is not None:
        tol = CONTACT_TOLERANCE
        hit = _disc_clearance(kernels, footprint.radius, poses[0], snapshot)
        if hit > tol and snapshot.grid is not None:
            hit = float(_grid_clearance_within(footprint, poses, snapshot.grid, tol)[0])
        return hit <= tol
    reach = footprint.circumscribed_radius + CONTACT_TOLERANCE + _BROAD_MARGIN
    return bool(_collisions(footprint, poses, _near_polygons(snapshot, poses[0], reach))[0])


def _disc_clearance(
    kernels: ModuleType, radius: float, pose: FloatArray, snapshot: Snapshot
) -> float:
    """``min`` of :func:`_circles_clearance` and :func:`_polygons_clearance` of a disc
    footprint at one pose ``(3,)``, compiled (the same floats)."""
    starts, ends = snapshot.edges
    return float(
        kernels.disc_clearance(
            float(pose[0]),
            float(pose[1]),
            float(radius),
            snapshot.circle_centers,
            snapshot.circle_radii,
            starts,
            ends,
            snapshot.edge_owner,
            len(snapshot.polygons),
        )
    )


_BROAD_MARGIN = 1e-6  # [m] beyond round-off: a polygon this far cannot be touched


def _near_polygons(snapshot: Snapshot, pose: FloatArray, reach: float) -> Snapshot:
    """``snapshot`` without the polygons whose bounding box is farther than ``reach`` [m]
    from ``pose`` (x, y) in x or y: they cannot touch a footprint within ``reach`` of it,
    so whether it touches anything is unchanged."""
    boxes = snapshot.polygon_boxes
    if len(boxes) == 0:
        return snapshot
    x, y = float(pose[0]), float(pose[1])
    near = (
        (boxes[:, 0] - reach <= x)
        & (boxes[:, 2] + reach >= x)
        & (boxes[:, 1] - reach <= y)
        & (boxes[:, 3] + reach >= y)
    )
    if near.all():
        return snapshot
    kept = tuple(p for p, k in zip(snapshot.polygons, near.tolist(), strict=True) if k)
    out = replace(snapshot, polygons=kept)
    keep_edges = near[snapshot.edge_owner]
    starts, ends = snapshot.edges
    out.__dict__["edges"] = (starts[keep_edges], ends[keep_edges])
    return out


def clearance(
    footprint: Footprint,
    pose: FloatArray,
    snapshot: Snapshot,
    max_distance: float = math.inf,
) -> float:
    """Exact distance [m] from the footprint at ``pose`` to the nearest obstacle.

    Args:
        footprint: The robot's outline (body frame).
        pose: ``(3,)`` pose (x [m], y [m], yaw [rad]).
        snapshot: Discs, polygons and occupancy grid.
        max_distance: Distances above this [m] are reported as ``max_distance``; it also
            bounds the occupancy-grid search window (with ``inf`` the window grows until
            an occupied cell is found or the whole grid is covered).

    Returns:
        ``min(distance, max_distance)`` [m]: 0 when touching or overlapping (never
        negative), ``inf`` for an empty world and ``max_distance = inf``.
    """
    if not max_distance >= 0:
        raise ValueError("max_distance must be >= 0 [m]")
    poses = _as_poses(pose)
    if footprint.radius is not None and (kernels := core_kernels()) is not None:
        best = min(_disc_clearance(kernels, footprint.radius, poses[0], snapshot), max_distance)
    else:
        d = _circles_clearance(footprint, poses, snapshot.circle_centers, snapshot.circle_radii)
        d = np.minimum(d, _polygons_clearance(footprint, poses, snapshot))
        best = min(float(d[0]), max_distance)
    if snapshot.grid is not None and best > 0:
        best = min(best, float(_grid_clearance(footprint, poses, snapshot.grid, best)[0]))
    return best


def points_clearance(footprint: Footprint, poses: FloatArray, points: FloatArray) -> FloatArray:
    """Distance [m] from the footprint at each pose to the nearest of a set of points.

    Exact for both footprint kinds. A disc footprint: KD-tree nearest distance minus the
    radius. A polygon: the point nearest to the pose's origin gives an upper bound ``u``
    on the clearance; only points within ``circumscribed_radius + u`` of the origin can
    be nearer, and those are fetched from the KD-tree (in rounds of growing ``k``), moved
    to the body frame and measured against the polygon. Vectorised over poses.

    Args:
        footprint: The robot's outline (body frame).
        poses: ``(..., 3)`` poses (x [m], y [m], yaw [rad]), e.g. rollouts ``(K, T, 3)``.
        points: ``(P, 2)`` obstacle points [m] in the world frame (e.g. ``Scan.points()``).

    Returns:
        ``(...)`` clearances [m], 0 for a point inside or on the footprint, ``inf`` when
        there are no points.
    """
    q = np.asarray(poses, dtype=float)
    if q.shape[-1:] != (3,):
        raise ValueError(f"poses must have shape (..., 3), got {q.shape}")
    shape = q.shape[:-1]
    flat = q.reshape(-1, 3)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    n_pts = len(pts)
    if n_pts == 0 or len(flat) == 0:
        return np.full(shape, np.inf)
    tree = cKDTree(pts)
    d0, i0 = tree.query(flat[:, :2])
    if footprint.radius is not None:
        return np.asarray(np.maximum(d0 - footprint.radius, 0.0).reshape(shape))
    assert footprint.polygon is not None
    poly = footprint.polygon
    rc = footprint.circumscribed_radius
    cos, sin = np.cos(flat[:, 2]), np.sin(flat[:, 2])
    bx, by = _to_body(pts[i0, 0], pts[i0, 1], flat[:, 0], flat[:, 1], cos, sin)
    best = np.maximum(_signed_distance(bx, by, poly), 0.0)
    pending = np.flatnonzero(best > 0)
    seen, k = 1, _KNN_FIRST
    while len(pending) and seen < n_pts:
        k = min(k, n_pts)
        radius = rc + best[pending]
        bound = float(radius.max()) * (1.0 + 1e-12) + 1e-12
        d, idx = tree.query(flat[pending, :2], k=k, distance_upper_bound=bound)
        d, idx = d.reshape(len(pending), k), idx.reshape(len(pending), k)
        # all k neighbours, not only those past the previous round's: the KD-tree orders
        # equidistant points arbitrarily, so a tie could hide one behind the slice
        new_d, new_i = d, idx
        within = new_d <= radius[:, None]
        safe = np.where(within, new_i, 0)
        p = pending[:, None]
        bx, by = _to_body(pts[safe, 0], pts[safe, 1], flat[p, 0], flat[p, 1], cos[p], sin[p])
        sd = np.where(within, np.maximum(_signed_distance(bx, by, poly), 0.0), np.inf)
        best[pending] = np.minimum(best[pending], sd.min(axis=1))
        # complete once the k-th neighbour lies beyond the search radius
        pending = pending[d[:, -1] <= radius]
        seen, k = k, 4 * k
    return np.asarray(best.reshape(shape))


def _densify(poses: FloatArray, max_step: float, reach: float) -> tuple[FloatArray, IntArray]:
    """Interpolate a pose sequence so that no outline point moves more than ``max_step``.

    Consecutive poses are joined linearly in ``(x, y, yaw)`` (yaw along the shorter way);
    a point at distance ``reach`` from the origin moves at most ``|dxy| + reach |dyaw|``.

    Returns:
        ``(dense (D, 3), owner (D,))``: the samples and, for each, the index of the pose
        that ends its segment (0 for the first pose itself).
    """
    if not max_step > 0:
        raise ValueError("max_step must be > 0 [m]")
    delta = np.diff(poses, axis=0)
    delta[:, 2] = wrap_angle(delta[:, 2])
    travel = np.hypot(delta[:, 0], delta[:, 1]) + reach * np.abs(delta[:, 2])
    counts = np.maximum(np.ceil(travel / max_step), 1).astype(np.int64)
    segment = np.repeat(np.arange(len(delta)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    fraction = (np.arange(len(segment)) - first + 1) / counts[segment]
    samples = poses[segment] + fraction[:, None] * delta[segment]
    dense = np.vstack([poses[:1], samples])
    owner = np.concatenate([[0], segment + 1]).astype(np.int64)
    return dense, owner


def first_collision(
    footprint: Footprint,
    poses: FloatArray,
    snapshot: Snapshot,
    max_step: float | None = None,
) -> int | None:
    """Index of the first pose of a driven path at which the footprint collides.

    Args:
        footprint: The robot's outline (body frame).
        poses: ``(N, 3)`` poses along the path, in driving order.
        snapshot: The world geometry.
        max_step: If given [m], the motion between consecutive poses is also checked,
            sampled so that no point of the outline moves more than ``max_step`` between
            samples (linear interpolation in x, y, yaw); the result is then the index of
            the first pose whose approach (from the previous pose) collides. With
            ``None`` only the given poses are checked.

    Returns:
        The index into ``poses``, or ``None`` when the whole path is free.
    """
    p = _as_poses(poses)
    if len(p) == 0:
        return None
    if max_step is None:
        hits = _collisions(footprint, p, snapshot)
        owner = np.arange(len(p))
    else:
        dense, owner = _densify(p, max_step, footprint.circumscribed_radius)
        hits = _collisions(footprint, dense, snapshot)
    if not np.any(hits):
        return None
    return int(owner[int(np.argmax(hits))])


def path_collides(
    footprint: Footprint,
    poses: FloatArray,
    snapshot: Snapshot,
    max_step: float | None = None,
) -> bool:
    """Whether the footprint collides anywhere along a path ``(N, 3)``.

    See :func:`first_collision` for ``max_step`` (swept check between the poses).
    """
    return first_collision(footprint, poses, snapshot, max_step) is not None


def out_of_bounds(
    footprint: Footprint, pose: FloatArray, bounds: tuple[float, float, float, float]
) -> bool:
    """Whether any part of the footprint at ``pose`` lies outside ``bounds``.

    Args:
        footprint: The robot's outline (body frame).
        pose: ``(3,)`` pose (x [m], y [m], yaw [rad]).
        bounds: ``(xmin, ymin, xmax, ymax)`` [m]; the boundary itself is inside.

    Returns:
        True when some point of the footprint is strictly outside.
    """
    p = np.asarray(pose, dtype=float)
    x0, y0, x1, y1 = bounds
    if footprint.radius is not None:
        r = footprint.radius
        return bool(p[0] - r < x0 or p[0] + r > x1 or p[1] - r < y0 or p[1] + r > y1)
    assert footprint.polygon is not None
    out = to_world(footprint.polygon, p)
    lo, hi = out.min(axis=0), out.max(axis=0)
    return bool(lo[0] < x0 or hi[0] > x1 or lo[1] < y0 or hi[1] > y1)
