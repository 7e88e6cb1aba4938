"""Compiled inner loops of the core layer (numba): nearest points, lidar rays, contacts.

Imported only on first use (see :mod:`hinav.core.compiled`); every kernel is compiled
once per machine and cached on disk (``cache=True``). Each is the loop form of a numpy
expression elsewhere in :mod:`hinav` (named in its docstring), written operation for
operation in the same order so that both give the same floats; the numpy form stays the
reference and the fallback, and the tests compare the two.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)
_inline = numba.njit(cache=True, nogil=True, inline="always")


@_inline
def _segment_distance(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> float:  # pragma: no cover - compiled
    """Distance [m] from ``(px, py)`` to the segment ``a``-``b`` [m], as
    :func:`hinav.core.geometry.point_segment_distance` forms it."""
    abx = bx - ax
    aby = by - ay
    apx = px - ax
    apy = py - ay
    denom = abx * abx + aby * aby
    t = (apx * abx + apy * aby) / max(denom, 1e-12)
    t = min(max(t, 0.0), 1.0)
    dx = px - (ax + t * abx)
    dy = py - (ay + t * aby)
    return math.sqrt(dx * dx + dy * dy)


@_inline
def _crosses(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> bool:  # pragma: no cover - compiled
    """Whether the ray from ``(px, py)`` towards +x crosses the edge ``a``-``b`` (the
    even-odd rule's test)."""
    return (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay)


@_jit
def nearest_points(queries: Any, points: Any) -> Any:  # pragma: no cover - compiled
    """Nearest of ``points`` ``(P, 2)`` [m] to each of ``queries`` ``(Q, 2)`` [m], by
    exhaustive search: ``(distances (Q,) [m], indices (Q,))``, the first index on a tie.

    The distance is ``sqrt(dx * dx + dy * dy)``, as ``scipy.spatial.cKDTree.query``
    forms it (the tests check that the two agree to the last bit). ``P >= 1``.
    """
    m = queries.shape[0]
    n = points.shape[0]
    dist = np.empty(m)
    index = np.empty(m, dtype=np.int64)
    for i in range(m):
        qx = queries[i, 0]
        qy = queries[i, 1]
        best = np.inf
        arg = 0
        for j in range(n):
            dx = qx - points[j, 0]
            dy = qy - points[j, 1]
            d2 = dx * dx + dy * dy
            if d2 < best:
                best = d2
                arg = j
        dist[i] = math.sqrt(best)
        index[i] = arg
    return dist, index


@_jit
def disc_clearance(
    x: float,
    y: float,
    radius: float,
    centers: Any,
    radii: Any,
    starts: Any,
    ends: Any,
    owner: Any,
    n_polygons: int,
) -> float:  # pragma: no cover - compiled
    """Clearance [m] of a disc footprint of ``radius`` [m] centred at ``(x, y)`` [m] from
    discs (``centers`` ``(N, 2)``, ``radii`` ``(N,)`` [m]) and polygons (their edges
    ``starts``, ``ends`` ``(E, 2)`` [m], ``owner`` ``(E,)`` the polygon of each edge):
    ``min`` of :func:`hinav.core.collision._circles_clearance` and
    ``_polygons_clearance`` for one pose (0 inside a polygon, never negative; ``inf``
    with neither)."""
    best = np.inf
    if radii.shape[0] > 0:
        dc = np.inf
        for j in range(radii.shape[0]):
            d = np.hypot(centers[j, 0] - x, centers[j, 1] - y) - radius - radii[j]
            if d < dc:
                dc = d
        best = max(dc, 0.0)
    n_edges = starts.shape[0]
    if n_polygons > 0:
        de = np.inf
        crossings = np.zeros(n_polygons, dtype=np.int64)
        for e in range(n_edges):
            ax = starts[e, 0]
            ay = starts[e, 1]
            bx = ends[e, 0]
            by = ends[e, 1]
            d = _segment_distance(x, y, ax, ay, bx, by)
            if d < de:
                de = d
            if _crosses(x, y, ax, ay, bx, by):
                crossings[owner[e]] += 1
        inside = False
        for i in range(n_polygons):
            if crossings[i] % 2 == 1:
                inside = True
        dp = 0.0 if inside else max(de - radius, 0.0)
        best = min(best, dp)
    return best


@_jit
def cast_polygons(
    ox: float,
    oy: float,
    directions: Any,
    starts: Any,
    ends: Any,
    owner: Any,
    n_polygons: int,
    max_range: float,
    best: Any,
) -> bool:  # pragma: no cover - compiled
    """The polygon part of :meth:`hinav.core.lidar.Lidar.cast`: lowers ``best`` ``(B,)``
    [m] in place to the distance along each unit direction ``(B, 2)`` from ``(ox, oy)``
    [m] to the first polygon edge (``starts``, ``ends`` ``(E, 2)`` [m], ``owner``
    ``(E,)`` each edge's polygon) within ``max_range`` [m] of the origin, as
    :func:`hinav.core.geometry.ray_segment_distance` computes it. Returns whether the
    origin is inside a polygon (even-odd; ``best`` is then untouched)."""
    n_edges = starts.shape[0]
    crossings = np.zeros(n_polygons, dtype=np.int64)
    for e in range(n_edges):
        ax = starts[e, 0]
        ay = starts[e, 1]
        bx = ends[e, 0]
        by = ends[e, 1]
        if _crosses(ox, oy, ax, ay, bx, by):
            crossings[owner[e]] += 1
    for i in range(n_polygons):
        if crossings[i] % 2 == 1:
            return True
    for e in range(n_edges):
        ax = starts[e, 0]
        ay = starts[e, 1]
        if not _segment_distance(ox, oy, ax, ay, ends[e, 0], ends[e, 1]) <= max_range:
            continue
        ex = ends[e, 0] - ax
        ey = ends[e, 1] - ay
        wx = ax - ox
        wy = ay - oy
        for k in range(directions.shape[0]):
            d0 = directions[k, 0]
            d1 = directions[k, 1]
            den = d0 * ey - d1 * ex
            if not abs(den) > 1e-12:
                continue
            s = (wx * ey - wy * ex) / den
            u = (wx * d1 - wy * d0) / den
            if s >= 0.0 and u >= 0.0 and u <= 1.0 and s < best[k]:
                best[k] = s
    return False
