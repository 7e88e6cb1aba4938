"""Paths: polylines with arc-length parametrisation (global and local paths).

A :class:`Path` is a polyline ``(N, 2)`` [m]. Positions, headings and signed curvatures
can be queried at any arc length ``s`` [m]; the nearest point to a position can be found
within an arc-length window so that a path that passes near itself does not make the
projection jump.

Curvature is the signed Menger curvature (``1/R`` of the circle through three
points, positive when the path turns left) of the point and the two path points at arc
lengths ``s -/+ h`` (``h = curvature_window / 2``, default 0.1 m), at any ``s``. The window
makes the curvature of a densely sampled polyline independent of its sampling: a
polyline's curvature is concentrated at its vertices, so the three-neighbour formula would
give spikes on a resampled arc. Heading at a vertex is the mean of the adjacent segments'
headings, interpolated linearly, so that a densely sampled arc has a heading that varies
smoothly.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass

import numpy as np

from hinav._types import FloatArray
from hinav.core.geometry import wrap_angle


@dataclass(frozen=True)
class Projection:
    """The nearest point of a path to a position.

    Attributes:
        s: Arc length of the nearest point [m].
        distance: Euclidean distance to it [m].
        point: The nearest point ``(2,)`` [m].
        segment: Index of the segment that holds it.
        lateral: Signed lateral offset [m] (positive: the position is left of the path).
    """

    s: float
    distance: float
    point: FloatArray
    segment: int
    lateral: float


class Path:
    """A polyline with arc-length queries.

    Args:
        points: ``(N, 2)`` vertices [m], N >= 2 after consecutive duplicates are dropped.

    Raises:
        ValueError: Fewer than two distinct points or non-finite values.
    """

    def __init__(self, points: FloatArray, curvature_window: float = 0.2) -> None:
        self.curvature_window = float(curvature_window)
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"path points must have shape (N, 2), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("path points must be finite")
        if len(pts) >= 2:
            keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
            pts = pts[keep]
        if len(pts) < 2:
            raise ValueError("a path needs at least two distinct points")
        self.points: FloatArray = np.ascontiguousarray(pts)
        seg = np.diff(pts, axis=0)
        self._seg = seg
        self._seg_len = np.linalg.norm(seg, axis=1)
        self.s: FloatArray = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self._seg_heading = np.arctan2(seg[:, 1], seg[:, 0])
        self._seg_len_safe = np.maximum(self._seg_len, 1e-12)
        self._seg_len2 = np.maximum(self._seg_len**2, 1e-24)
        self._s_list: list[float] = self.s.tolist()
        # coordinates and segment components as contiguous 1-D arrays (curvature queries)
        self._x, self._y = self.points[:, 0].copy(), self.points[:, 1].copy()
        self._seg_x, self._seg_y = seg[:, 0].copy(), seg[:, 1].copy()
        self._vertex_heading = self._compute_vertex_heading()
        self._vertex_curvature = self._compute_vertex_curvature()

    # ------------------------------------------------------------------ construction
    def _compute_vertex_heading(self) -> FloatArray:
        h = np.unwrap(self._seg_heading)
        vertex = np.empty(len(self.points))
        vertex[0] = h[0]
        vertex[-1] = h[-1]
        if len(h) > 1:
            vertex[1:-1] = 0.5 * (h[:-1] + h[1:])
        return vertex

    def _compute_vertex_curvature(self) -> FloatArray:
        return self._stencil_curvature(self.s)

    def _stencil_curvature(self, s: FloatArray) -> FloatArray:
        s = np.asarray(s, dtype=float)
        length = self.length
        h = min(0.5 * self.curvature_window, length / 3.0)
        # the stencil s - h, s, s + h, moved inwards at the ends so it stays on the path
        # (0 <= h <= length - h, so clipping to [h, length - h] also clips to [0, length])
        centre = np.minimum(np.maximum(s.reshape(-1), h), length - h)
        n = len(centre)
        x, y = self._coords_at_raw(np.concatenate([centre - h, centre, centre + h]))
        xa, xm, xb = x[:n], x[n : 2 * n], x[2 * n :]
        ya, ym, yb = y[:n], y[n : 2 * n], y[2 * n :]
        ax, ay = xm - xa, ym - ya
        bx, by = xb - xm, yb - ym
        cx, cy = xb - xa, yb - ya
        cross = ax * by - ay * bx
        # |a| |b| |c| with the sums of squares numpy's norm forms
        denom = np.sqrt(ax * ax + ay * ay) * np.sqrt(bx * bx + by * by)
        denom *= np.sqrt(cx * cx + cy * cy)
        k = np.where(denom > 1e-12, 2.0 * cross / np.maximum(denom, 1e-12), 0.0)
        return np.asarray(k.reshape(s.shape))

    def _coords_at_raw(self, s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(x, y)`` [m] at arc lengths ``s`` ``(n,)`` within [0, length] [m]."""
        i = np.searchsorted(self.s, s, side="right") - 1
        i = np.minimum(np.maximum(i, 0), len(self._seg) - 1)
        t = (s - self.s[i]) / self._seg_len_safe[i]
        return self._x[i] + t * self._seg_x[i], self._y[i] + t * self._seg_y[i]

    # ------------------------------------------------------------------ basics
    @property
    def length(self) -> float:
        """Total arc length [m]."""
        return float(self.s[-1])

    @property
    def start(self) -> FloatArray:
        return np.asarray(self.points[0])

    @property
    def end(self) -> FloatArray:
        return np.asarray(self.points[-1])

    def __len__(self) -> int:
        return len(self.points)

    def __repr__(self) -> str:
        return f"Path({len(self.points)} points, {self.length:.2f} m)"

    # ------------------------------------------------------------------ queries at s
    def _locate(self, s: FloatArray) -> tuple[FloatArray, np.ndarray, FloatArray]:
        s = np.minimum(np.maximum(np.asarray(s, dtype=float), 0.0), self.length)
        i = np.searchsorted(self.s, s, side="right") - 1
        i = np.minimum(np.maximum(i, 0), len(self._seg) - 1)
        t = (s - self.s[i]) / self._seg_len_safe[i]
        return s, i, t

    def _point_scalar(self, s: float) -> tuple[FloatArray, int]:
        """Position ``(2,)`` at one arc length and its segment (the fast scalar path)."""
        s = min(max(s, 0.0), self.length)
        i = min(max(bisect_right(self._s_list, s) - 1, 0), len(self._seg) - 1)
        t = (s - self._s_list[i]) / self._seg_len_safe[i]
        return self.points[i] + t * self._seg[i], i

    def point_and_segment(self, s: float) -> tuple[FloatArray, int]:
        """Position ``(2,)`` [m] at one arc length ``s`` [m] and the index of its segment."""
        return self._point_scalar(float(s))

    @property
    def segment_headings(self) -> FloatArray:
        """``(N - 1,)`` heading of each segment [rad]."""
        return self._seg_heading

    def point_at(self, s: FloatArray | float) -> FloatArray:
        """Positions ``(..., 2)`` [m] at arc lengths ``s`` (clipped to [0, length]) [m]."""
        if isinstance(s, float | int):
            return self._point_scalar(float(s))[0]
        _, i, t = self._locate(np.asarray(s, dtype=float))
        return np.asarray(self.points[i] + t[..., None] * self._seg[i])

    def heading_at(self, s: FloatArray | float) -> FloatArray:
        """Tangent headings [rad] in (-pi, pi] at arc lengths ``s`` [m]."""
        _, i, t = self._locate(np.asarray(s, dtype=float))
        h = (1.0 - t) * self._vertex_heading[i] + t * self._vertex_heading[i + 1]
        return wrap_angle(h)

    def points_and_headings_at(self, s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`point_at` ``(..., 2)`` [m] and :meth:`heading_at` ``(...)`` [rad] of arc
        lengths ``s`` [m] at once (the segments are looked up once)."""
        _, i, t = self._locate(np.asarray(s, dtype=float))
        points = np.asarray(self.points[i] + t[..., None] * self._seg[i])
        h = (1.0 - t) * self._vertex_heading[i] + t * self._vertex_heading[i + 1]
        return points, wrap_angle(h)

    def segment_heading_at(self, s: FloatArray | float) -> FloatArray:
        """Heading [rad] of the segment that contains ``s`` (piecewise constant)."""
        _, i, _ = self._locate(np.asarray(s, dtype=float))
        return np.asarray(self._seg_heading[i])

    def curvature_at(self, s: FloatArray | float) -> FloatArray:
        """Signed curvature [1/m] at arc lengths ``s`` [m] (positive: turning left).

        The Menger curvature of the path points at ``s - h``, ``s`` and ``s + h``
        (``h = curvature_window / 2``); see the module docstring.
        """
        return self._stencil_curvature(np.asarray(s, dtype=float))

    def kernel_args(self) -> tuple[tuple[FloatArray, ...], FloatArray, float]:
        """The arrays and constants compiled kernels read (the MPC's, ``hinav.control.mpc``).

        Returns:
            ``((s, x, y, seg_x, seg_y, seg_len), vertex_heading, h)``: vertex arc lengths
            ``(N,)`` [m], vertex coordinates ``(N,)`` [m], segment components ``(N - 1,)``
            [m], segment lengths floored at 1e-12 ``(N - 1,)`` [m], the unwrapped vertex
            headings ``(N,)`` [rad] and the curvature stencil's half-width ``h`` [m].
        """
        segments = (self.s, self._x, self._y, self._seg_x, self._seg_y, self._seg_len_safe)
        h = min(0.5 * self.curvature_window, self.length / 3.0)
        return segments, self._vertex_heading, h

    @property
    def vertex_curvature(self) -> FloatArray:
        """Signed curvature [1/m] at each vertex ``(N,)``."""
        return self._vertex_curvature

    # ------------------------------------------------------------------ projection
    def project(
        self, position: FloatArray, s_min: float | None = None, s_max: float | None = None
    ) -> Projection:
        """The nearest point of the path to ``position`` ``(2,)`` [m].

        Args:
            position: ``(2,)`` [m].
            s_min: Only consider the path from this arc length on [m].
            s_max: Only consider the path up to this arc length [m].
        """
        p = np.asarray(position, dtype=float)[:2]
        n_seg = len(self._seg)
        lo = 0 if s_min is None else min(max(bisect_left(self._s_list, s_min) - 1, 0), n_seg - 1)
        hi = (
            n_seg
            if s_max is None
            else min(max(bisect_left(self._s_list, s_max) + 1, lo + 1), n_seg)
        )
        a = self.points[lo:hi]
        d = self._seg[lo:hi]
        rel_a = p - a
        t = np.einsum("ij,ij->i", rel_a, d) / self._seg_len2[lo:hi]
        t = np.minimum(np.maximum(t, 0.0), 1.0)
        off = rel_a - t[:, None] * d
        j = int(np.argmin(np.einsum("ij,ij->i", off, off)))
        seg = lo + j
        s = float(self._s_list[seg] + t[j] * self._seg_len[seg])
        if s_min is not None:
            s = max(s, min(float(s_min), self.length))
        if s_max is not None:
            s = min(s, float(s_max))
        point, _ = self._point_scalar(s)
        dvec = self._seg[seg]
        rx, ry = float(p[0] - point[0]), float(p[1] - point[1])
        lateral = (float(dvec[0]) * ry - float(dvec[1]) * rx) / float(self._seg_len_safe[seg])
        return Projection(
            s=s, distance=math.hypot(rx, ry), point=point, segment=seg, lateral=lateral
        )

    def project_many(
        self, positions: FloatArray, chunk: int = 512
    ) -> tuple[FloatArray, FloatArray]:
        """Nearest points for many positions at once (no arc-length window).

        Args:
            positions: ``(P, 2)`` [m].

        Returns:
            ``(s (P,) [m], nearest points (P, 2) [m])``.
        """
        pos = np.asarray(positions, dtype=float)[:, :2]
        out_s = np.empty(len(pos))
        out_p = np.empty((len(pos), 2))
        a = self.points[:-1]
        length2 = np.maximum(self._seg_len**2, 1e-24)
        for lo in range(0, len(pos), chunk):
            p = pos[lo : lo + chunk, None, :]  # (C, 1, 2)
            t = np.clip(np.sum((p - a) * self._seg, axis=2) / length2, 0.0, 1.0)
            closest = a + t[..., None] * self._seg  # (C, E, 2)
            dist2 = np.sum((closest - p) ** 2, axis=2)
            j = np.argmin(dist2, axis=1)
            rows = np.arange(len(j))
            out_s[lo : lo + chunk] = self.s[j] + t[rows, j] * self._seg_len[j]
            out_p[lo : lo + chunk] = closest[rows, j]
        return out_s, out_p

    # ------------------------------------------------------------------ derived paths
    def resample(self, spacing: float) -> Path:
        """The same polyline sampled every ``spacing`` [m] (the end point kept)."""
        if not spacing > 0:
            raise ValueError("spacing must be > 0 [m]")
        n = max(int(np.ceil(self.length / spacing)), 1)
        s = np.linspace(0.0, self.length, n + 1)
        return Path(self.point_at(s), self.curvature_window)

    def slice(self, s0: float, s1: float, spacing: float | None = None) -> Path:
        """The part between arc lengths ``s0 < s1`` [m], keeping interior vertices."""
        s0 = float(np.clip(s0, 0.0, self.length))
        s1 = float(np.clip(s1, 0.0, self.length))
        if s1 - s0 < 1e-9:
            s1 = min(self.length, s0 + 1e-6)
            s0 = max(0.0, s1 - 1e-6)
        if spacing is not None:
            n = max(int(np.ceil((s1 - s0) / spacing)), 1)
            return Path(self.point_at(np.linspace(s0, s1, n + 1)), self.curvature_window)
        inner = (self.s > s0) & (self.s < s1)
        pts = np.vstack([self.point_at(s0)[None], self.points[inner], self.point_at(s1)[None]])
        return Path(pts, self.curvature_window)

    def poses(self) -> FloatArray:
        """``(N, 3)`` vertices with their tangent headings (x [m], y [m], yaw [rad])."""
        return np.column_stack([self.points, wrap_angle(self._vertex_heading)])


def round_corners(points: FloatArray, radius: float, spacing: float = 0.05) -> FloatArray:
    """Replace each interior corner of a polyline by a circular arc of ``radius`` [m].

    The arc is tangent to both segments; where a segment is too short for the full radius
    the tangent length is limited to half of each adjacent segment (a tighter arc).

    Args:
        points: ``(N, 2)`` polyline vertices [m].
        radius: Corner radius [m].
        spacing: Approximate spacing of the arc points [m].

    Returns:
        ``(M, 2)`` polyline with the rounded corners.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3 or radius <= 0:
        return pts.copy()
    out = [pts[0]]
    for i in range(1, len(pts) - 1):
        a, b, c = pts[i - 1], pts[i], pts[i + 1]
        u = b - a
        w = c - b
        lu, lw = float(np.linalg.norm(u)), float(np.linalg.norm(w))
        if lu < 1e-9 or lw < 1e-9:
            continue
        u, w = u / lu, w / lw
        turn = float(np.arctan2(u[0] * w[1] - u[1] * w[0], float(np.dot(u, w))))
        if abs(turn) < 1e-6:
            out.append(b)
            continue
        tangent = radius * np.tan(abs(turn) / 2.0)
        tangent = min(tangent, 0.5 * lu, 0.5 * lw)
        r = tangent / np.tan(abs(turn) / 2.0)
        p0 = b - u * tangent
        normal = np.array([-u[1], u[0]]) * np.sign(turn)
        center = p0 + normal * r
        start_angle = np.arctan2(p0[1] - center[1], p0[0] - center[0])
        n = max(int(np.ceil(abs(turn) * r / spacing)), 2)
        angles = start_angle + np.sign(turn) * np.linspace(0.0, abs(turn), n + 1)
        out.extend(center + r * np.stack([np.cos(angles), np.sin(angles)], axis=1))
    out.append(pts[-1])
    return np.asarray(np.vstack(out))


@dataclass
class ProjectionTracker:
    """Keeps the robot's projection on a path continuous from cycle to cycle.

    The nearest point is searched in a window around the previous arc length, so a path
    that comes back near itself does not make the projection jump ahead or back.

    Attributes:
        back: How far behind the previous projection to search [m].
        ahead: How far ahead of it to search [m].
    """

    back: float = 0.5
    ahead: float = 2.0
    _version: int = -1
    _s: float | None = None

    def reset(self) -> None:
        self._version = -1
        self._s = None

    def project(
        self, path: Path, position: FloatArray, version: int, s_hint: float | None = None
    ) -> Projection:
        if version != self._version or self._s is None:
            self._version = version
            proj = (
                path.project(position)
                if s_hint is None
                else path.project(position, s_hint - self.back, s_hint + self.ahead)
            )
            if s_hint is None:
                # near a self-crossing prefer the earliest match close to the start
                first = path.project(position, 0.0, min(path.length, 2.0 * self.ahead))
                if first.distance <= proj.distance + 1e-6:
                    proj = first
        else:
            proj = path.project(position, self._s - self.back, self._s + self.ahead)
            if proj.distance > 2.0 * self.ahead:  # lost it: search the whole path
                proj = path.project(position)
        self._s = proj.s
        return proj
