"""Planar geometry used by the worlds, the lidar, collision checks and the planners.

All functions are vectorised over leading dimensions; positions are in metres, angles in
radians. Poses are ``(x, y, yaw)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hinav._types import BoolArray, FloatArray

_EPS = 1e-12


def wrap_angle(angle: FloatArray | float) -> FloatArray:
    """Wrap angles to the interval (-pi, pi] [rad].

    Args:
        angle: Any shape [rad].

    Returns:
        The same shape, each value in (-pi, pi].
    """
    a = np.asarray(angle, dtype=float)
    wrapped = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return np.asarray(wrapped, dtype=float)


def wrap_angle_scalar(angle: float) -> float:
    """:func:`wrap_angle` of one angle [rad] in plain floats (the same result bit for bit:
    Python's float ``%`` is numpy's ``mod``)."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


def rotation(yaw: float) -> FloatArray:
    """The 2x2 rotation matrix of ``yaw`` [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def to_world(points: FloatArray, pose: FloatArray) -> FloatArray:
    """Body-frame points ``(..., 2)`` [m] to the world frame of ``pose`` (x, y, yaw)."""
    pose = np.asarray(pose, dtype=float)
    return np.asarray(points, dtype=float) @ rotation(float(pose[2])).T + pose[:2]


def to_body(points: FloatArray, pose: FloatArray) -> FloatArray:
    """World-frame points ``(..., 2)`` [m] to the body frame of ``pose`` (x, y, yaw)."""
    pose = np.asarray(pose, dtype=float)
    return (np.asarray(points, dtype=float) - pose[:2]) @ rotation(float(pose[2]))


def polygon_edges(polygon: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Start and end points ``(M, 2)`` of the closed polygon ``(M, 2)``'s edges."""
    poly = np.asarray(polygon, dtype=float)
    return poly, np.roll(poly, -1, axis=0)


def signed_area(polygon: FloatArray) -> float:
    """Signed area [m^2] of a simple polygon ``(M, 2)``: positive when counter-clockwise."""
    x, y = np.asarray(polygon, dtype=float).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def is_convex(polygon: FloatArray) -> bool:
    """Whether the simple polygon ``(M, 2)`` is convex (collinear vertices allowed)."""
    a, b = polygon_edges(polygon)
    e = b - a
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    return bool(np.all(cross >= -1e-12) or np.all(cross <= 1e-12))


def segments_self_intersect(polygon: FloatArray) -> bool:
    """Whether any two non-adjacent edges of the closed polygon ``(M, 2)`` cross."""
    a, b = polygon_edges(polygon)
    m = len(a)
    if m < 4:
        return False
    hit = segments_intersect(a[:, None], b[:, None], a[None, :], b[None, :])
    idx = np.arange(m)
    adjacent = (
        (idx[:, None] == idx[None, :])
        | ((idx[:, None] + 1) % m == idx[None, :])
        | ((idx[None, :] + 1) % m == idx[:, None])
    )
    return bool(np.any(hit & ~adjacent))


def closest_point_on_segments(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """The point of each segment nearest to each point, broadcasting.

    Args:
        points: ``(..., 2)`` [m].
        a: Segment starts, broadcastable against ``points`` ``(..., 2)`` [m].
        b: Segment ends, same shape as ``a`` [m].

    Returns:
        The broadcast shape ``(..., 2)`` [m].
    """
    p = np.asarray(points, dtype=float)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ab = b - a
    ap = p - a
    denom = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum(ap * ab, axis=-1) / np.maximum(denom, _EPS), 0.0, 1.0)
    return np.asarray(a + t[..., None] * ab, dtype=float)


def point_segment_distance(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Euclidean distance [m] from points to segments, broadcasting.

    Args:
        points: ``(..., 2)`` [m].
        a: Segment starts, broadcastable against ``points`` ``(..., 2)`` [m].
        b: Segment ends, same shape as ``a`` [m].

    Returns:
        The broadcast shape without the last axis [m].
    """
    p = np.asarray(points, dtype=float)
    closest = closest_point_on_segments(p, a, b)
    return np.asarray(np.linalg.norm(p - closest, axis=-1), dtype=float)


def points_in_polygon(points: FloatArray, polygon: FloatArray) -> BoolArray:
    """Even-odd test of points ``(..., 2)`` against a simple polygon ``(M, 2)``.

    Points exactly on the boundary may fall either way; callers that need a closed test
    combine this with :func:`point_segment_distance`.
    """
    p = np.asarray(points, dtype=float)
    a, b = polygon_edges(polygon)
    px = p[..., 0, None]
    py = p[..., 1, None]
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    straddles = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
    crossings = straddles & (px < x_cross)
    return np.asarray(np.count_nonzero(crossings, axis=-1) % 2 == 1)


def polygon_distance(points: FloatArray, polygon: FloatArray) -> FloatArray:
    """Signed distance [m] from points ``(..., 2)`` to a polygon ``(M, 2)``.

    Positive outside, negative inside, zero on the boundary.
    """
    a, b = polygon_edges(polygon)
    p = np.asarray(points, dtype=float)
    d = point_segment_distance(p[..., None, :], a, b).min(axis=-1)
    return np.asarray(np.where(points_in_polygon(p, polygon), -d, d), dtype=float)


def points_in_polygons(
    points: FloatArray,
    polygons: Sequence[FloatArray],
    edges: tuple[FloatArray, FloatArray] | None = None,
) -> BoolArray:
    """Even-odd test of points against several simple polygons at once.

    The edges of all polygons are tested in one vectorised pass (no loop over polygons
    or points), so this is the fast way to ask "is this point inside any obstacle".
    Points exactly on a boundary may fall either way, as in :func:`points_in_polygon`.

    Args:
        points: ``(..., 2)`` [m].
        polygons: ``P`` polygons, each ``(M_i, 2)`` [m] with ``M_i >= 3``.
        edges: The polygons' edges concatenated in order, ``(starts (E, 2), ends (E, 2))``
            with ``E = sum(M_i)`` (e.g. :attr:`Snapshot.edges`), to avoid rebuilding them.

    Returns:
        ``(..., P)`` bool, ``[..., i]`` true when the point is inside polygon ``i``.
    """
    p = np.asarray(points, dtype=float)
    if len(polygons) == 0:
        return np.zeros((*p.shape[:-1], 0), dtype=bool)
    if edges is None:
        a = np.concatenate([np.asarray(q, dtype=float) for q in polygons])
        b = np.concatenate([np.roll(np.asarray(q, dtype=float), -1, axis=0) for q in polygons])
    else:
        a, b = edges
    offsets = np.zeros(len(polygons), dtype=np.intp)
    offsets[1:] = np.cumsum([len(q) for q in polygons[:-1]])
    px = p[..., 0, None]
    py = p[..., 1, None]
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    straddles = (ay > py) != (by > py)
    dy = np.where(by == ay, 1.0, by - ay)  # only used where the edge straddles, so dy != 0
    crossings = straddles & (px < ax + (py - ay) * (bx - ax) / dy)
    counts = np.add.reduceat(crossings.astype(np.intp), offsets, axis=-1)
    return np.asarray(counts % 2 == 1)


def _orient(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    return np.asarray(
        (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
        - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])
    )


def _on_segment(a: FloatArray, b: FloatArray, p: FloatArray) -> BoolArray:
    return np.asarray(
        (np.minimum(a[..., 0], b[..., 0]) - 1e-12 <= p[..., 0])
        & (p[..., 0] <= np.maximum(a[..., 0], b[..., 0]) + 1e-12)
        & (np.minimum(a[..., 1], b[..., 1]) - 1e-12 <= p[..., 1])
        & (p[..., 1] <= np.maximum(a[..., 1], b[..., 1]) + 1e-12)
    )


def segments_intersect(a1: FloatArray, b1: FloatArray, a2: FloatArray, b2: FloatArray) -> BoolArray:
    """Whether segments ``a1-b1`` and ``a2-b2`` intersect (touching counts), broadcasting."""
    a1, b1, a2, b2 = (np.asarray(v, dtype=float) for v in (a1, b1, a2, b2))
    d1 = _orient(a2, b2, a1)
    d2 = _orient(a2, b2, b1)
    d3 = _orient(a1, b1, a2)
    d4 = _orient(a1, b1, b2)
    proper = (((d1 > 0) & (d2 < 0)) | ((d1 < 0) & (d2 > 0))) & (
        ((d3 > 0) & (d4 < 0)) | ((d3 < 0) & (d4 > 0))
    )
    tol = 1e-12
    touch = (
        ((np.abs(d1) <= tol) & _on_segment(a2, b2, a1))
        | ((np.abs(d2) <= tol) & _on_segment(a2, b2, b1))
        | ((np.abs(d3) <= tol) & _on_segment(a1, b1, a2))
        | ((np.abs(d4) <= tol) & _on_segment(a1, b1, b2))
    )
    return np.asarray(proper | touch)


def polygons_intersect(p: FloatArray, q: FloatArray) -> bool:
    """Whether two simple polygons ``(M, 2)`` and ``(N, 2)`` overlap or touch."""
    pa, pb = polygon_edges(p)
    qa, qb = polygon_edges(q)
    if np.any(segments_intersect(pa[:, None], pb[:, None], qa[None, :], qb[None, :])):
        return True
    return bool(points_in_polygon(p[0], q) or points_in_polygon(q[0], p))


def ray_segment_distance(
    origin: FloatArray, directions: FloatArray, a: FloatArray, b: FloatArray
) -> FloatArray:
    """Distance [m] along rays to segments; ``inf`` where a ray misses.

    Args:
        origin: Ray origin ``(2,)`` [m].
        directions: Unit ray directions ``(B, 2)``.
        a: Segment starts ``(E, 2)`` [m].
        b: Segment ends ``(E, 2)`` [m].

    Returns:
        ``(B, E)`` distances [m].
    """
    o = np.asarray(origin, dtype=float)
    d = np.asarray(directions, dtype=float)[:, None, :]
    e = (np.asarray(b, dtype=float) - np.asarray(a, dtype=float))[None, :, :]
    w = (np.asarray(a, dtype=float) - o)[None, :, :]
    denom = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / denom
        u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / denom
    ok = (np.abs(denom) > _EPS) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
    return np.where(ok, t, np.inf)


def ray_circle_distance(
    origin: FloatArray, directions: FloatArray, centers: FloatArray, radii: FloatArray
) -> FloatArray:
    """Distance [m] along rays to the first crossing of circles; ``inf`` where a ray misses.

    A ray whose origin is inside a circle hits it at distance 0.

    Args:
        origin: ``(2,)`` [m].
        directions: Unit directions ``(B, 2)``.
        centers: ``(N, 2)`` [m].
        radii: ``(N,)`` [m].

    Returns:
        ``(B, N)`` distances [m].
    """
    o = np.asarray(origin, dtype=float)
    d = np.asarray(directions, dtype=float)
    c = np.asarray(centers, dtype=float) - o
    r = np.asarray(radii, dtype=float)
    proj = d @ c.T  # (B, N)
    c2 = np.sum(c * c, axis=1)  # (N,)
    disc = proj * proj - (c2 - r * r)[None, :]
    inside = (c2 <= r * r)[None, :]
    with np.errstate(invalid="ignore"):
        t = proj - np.sqrt(disc)
    hit = (disc >= 0.0) & (t >= 0.0)
    return np.where(inside, 0.0, np.where(hit, t, np.inf))
