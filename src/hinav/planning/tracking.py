"""Tracking moving obstacles in the scan, and predicting where they will be.

Beyond the paper (its future work asks for obstacle-motion modelling): the planners see
the world only through the lidar, and a static view of a walking person makes the local
path cross the person's way. Each scan's points are grouped into clusters (points closer
than ``cluster_distance`` belong together); clusters no larger than ``max_size`` (people,
carts, boxes) are tracked from scan to scan by nearest centroid within a gate, and their
velocity is the least-squares slope of its centroid over the last ``velocity_window``
seconds (smoothed exponentially while the track is younger). Two clusters merging or one
splitting (the centroid jumps by half the cluster distance as the point count changes by
more than 60 %, or the centroid jumps faster than ``max_speed``) leave the velocity as
it was, and the fit starts again from there. A track that has moved consistently faster
than ``min_speed`` for ``min_age`` scans, its centroid farther than its own extent from
where it was within ``travel_window`` (the visible arc of a post wanders only within the
post), is *moving*.
The planner predicts moving tracks (:mod:`hinav.planning.prediction`); those that walk
along its path have their points swept along their velocity over ``horizon`` seconds
and placed along their trail of the last ``memory`` seconds, and added to the obstacles
the planner avoids: the local path passes behind the person rather than in front of
them, and keeps off the stretch a person paces back and forth on (people in shared
spaces come back; a constant-velocity guess alone misses every turn). Those that cross
it are yielded to (:mod:`hinav.planning.yielding`).

Large clusters (walls, racks) are never tracked: the visible part of a wall slides as the
robot drives and would read as motion. For the same reason a cluster only counts as
moving when its *points* moved, not just its centroid: at least half of them must lie
farther than ``displacement`` from the surface seen ``baseline`` seconds earlier (that
scan's points joined beam to beam into segments where they are close). The centroid of a
box shifts as the robot drives around it and its sides come into view, and the beams'
hits slide along a wall as the robot moves, but the surfaces are still where they were.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections.abc import Collection
from dataclasses import dataclass, field

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from hinav._types import FloatArray
from hinav.config import Config, NonNegFloat, PosFloat, PosInt, UnitFloat


class TrackingConfig(Config):
    """Parameters of the moving-obstacle tracker."""

    cluster_distance: PosFloat = Field(0.25, description="Points closer than this cluster [m].")
    max_size: PosFloat = Field(1.0, description="Larger clusters are static structure [m].")
    pair_distance: NonNegFloat = Field(
        0.45,
        le=2.0,
        description="Clusters this small and closer than this are one object when together "
        "they stay within max_size: a person's two legs, seen apart through the gap between them, "
        "are one track, not two that split and merge from scan to scan (0: never) [m].",
    )
    gate: PosFloat = Field(0.5, description="Association gate between scans [m].")
    min_speed: PosFloat = Field(0.15, description="Slower tracks count as still [m/s].")
    max_speed: PosFloat = Field(
        2.5,
        description="A centroid jumping faster than this between scans is a merge or a "
        "split of clusters, not motion: the track keeps its velocity [m/s].",
    )
    min_age: PosInt = Field(5, description="Scans a track must live before it counts [-].")
    smoothing: UnitFloat = Field(
        0.5, description="Weight of the newest velocity estimate in the average [-]."
    )
    velocity_window: NonNegFloat = Field(
        0.8,
        le=10.0,
        description="The velocity is the least-squares slope of the centroid over this "
        "long, once three scans span it (0: exponential smoothing only) [s].",
    )
    horizon: PosFloat = Field(
        2.0, le=10.0, description="Sweep moving clusters this far ahead [s] (<= 10)."
    )
    sweep_step: PosFloat = Field(
        0.1, ge=0.01, description="Spacing of the swept copies [m] (>= 0.01)."
    )
    baseline: PosFloat = Field(0.8, description="Compare with the scan this long ago [s].")
    displacement: PosFloat = Field(
        0.1, description="A point farther than this from the old scan has moved [m]."
    )
    min_points: PosInt = Field(3, description="Smaller clusters are not tracked [-].")
    range_margin: NonNegFloat = Field(
        0.3, description="Points this close to the lidar's maximum range are not tracked [m]."
    )
    coast: NonNegFloat = Field(
        1.0,
        le=10.0,
        description="A moving track that is not seen (a dropped scan, an occlusion) keeps "
        "its velocity this long, then stands still [s].",
    )
    memory: NonNegFloat = Field(
        6.0, description="Keep off where a moving track has been this recently [s]."
    )
    travel_window: NonNegFloat = Field(
        10.0,
        le=30.0,
        description="A track counts as moving only while its centroid is farther than its "
        "own extent plus ``displacement`` from where it was within this long: the visible "
        "part of a static object (a post seen from a passing robot) wanders only within "
        "the object (0: no such check) [s].",
    )
    trail: NonNegFloat = Field(
        15.0,
        le=120.0,
        description="A track keeps the trail of its centroids this long (at least "
        "``memory``): the prediction tells a person pacing to and fro from one walking "
        "past by it [s].",
    )
    prior_margin: NonNegFloat = Field(
        0.15,
        description="Scan points this close to an obstacle of the known (prior) map are "
        "that obstacle and are not tracked: a pillar's visible arc shifts as the robot "
        "passes it and would read as motion (0: track every point) [m].",
    )


@dataclass
class Track:
    """One tracked cluster.

    Attributes:
        centroid: ``(2,)`` [m].
        velocity: ``(2,)`` smoothed velocity [m/s].
        points: ``(P, 2)`` the cluster's latest points [m].
        age: Scans since the track started.
        moving_for: Consecutive scans it has been faster than ``min_speed``.
    """

    centroid: FloatArray
    velocity: FloatArray
    points: FloatArray
    age: int = 1
    moving_for: int = 0
    trail: list[tuple[float, FloatArray]] = field(default_factory=list)
    moved_at: float | None = None
    seen_at: float = 0.0
    fit_from: float = -np.inf  # [s] the velocity fit starts here (after a merge or split)
    ident: int = -1  # the same for the track's whole life (new tracks count up)
    extent: float = 0.0  # [m] the largest bounding-box diagonal its cluster had

    @property
    def speed(self) -> float:
        return float(np.hypot(*self.velocity))


def cluster(points: FloatArray, distance: float, wrap: bool = True) -> np.ndarray:
    """Cluster labels ``(P,)`` of scan points ``(P, 2)`` in beam order.

    Consecutive points closer than ``distance`` [m] belong together (the usual lidar
    segmentation, linear in the number of points); with ``wrap`` the last and the first
    point may join too (a full-circle scan).
    """
    p = np.asarray(points, dtype=float)
    n = len(p)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    breaks = np.linalg.norm(np.diff(p, axis=0), axis=1) > distance
    labels = np.concatenate([[0], np.cumsum(breaks)]).astype(np.int64)
    if wrap and n > 2 and labels[-1] > 0 and np.linalg.norm(p[-1] - p[0]) <= distance:
        labels[labels == labels[-1]] = 0
    return labels


def _recent(trail: list[tuple[float, FloatArray]], time: float, within: float) -> int:
    """The first index of the time-ordered ``trail`` whose entries are at most ``within``
    [s] before ``time`` [s] (``time - t <= within``): the entries kept form a suffix, as
    ``time - t`` never grows along the trail."""
    return bisect_left(trail, True, key=lambda e: time - e[0] <= within)


def _since(trail: list[tuple[float, FloatArray]], start: int, since: float) -> int:
    """The first index from ``start`` of the time-ordered ``trail`` with ``t >= since``."""
    return bisect_left(trail, True, lo=start, key=lambda e: e[0] >= since)


def _fitted_velocity(
    trail: list[tuple[float, FloatArray]], time: float, since: float, window: float
) -> FloatArray | None:
    """Least-squares slope [m/s] of the trail's centroids over the last ``window`` seconds
    (none before ``since``), or ``None`` with fewer than three of them or ``window`` 0.

    Far less noisy than a scan-to-scan difference: the centroid of a person seen from a
    moving, noisily localised robot wobbles by centimetres from scan to scan, which is
    tenths of a metre per second over one scan period.
    """
    if window <= 0.0:
        return None
    recent = trail[_since(trail, _recent(trail, time, window + 1e-9), since) :]
    if len(recent) < 3:
        return None
    ts = np.array([t for t, _ in recent])
    cs = np.array([c for _, c in recent])
    tc = ts - ts.mean()
    denom = float(tc @ tc)
    if denom <= 0.0:
        return None
    return np.asarray(tc @ (cs - cs.mean(axis=0)) / denom, dtype=float)


class _Surface:
    """A scan's points in beam order, joined into segments where neighbours are close.

    The segments and their KD-tree are built on the first query: most scans are never
    compared against (only a moving track's points are, ``baseline`` seconds later).
    """

    def __init__(self, points: FloatArray, link: float) -> None:
        self._points = np.asarray(points, dtype=float)
        self._link = float(link)
        self._built: tuple[FloatArray, FloatArray, cKDTree, int] | None = None

    def _build(self) -> tuple[FloatArray, FloatArray, cKDTree, int]:
        if self._built is None:
            p = self._points
            if len(p) >= 2:
                gap = np.linalg.norm(np.diff(p, axis=0), axis=1)
                keep = gap <= self._link
                a = np.vstack([p[:-1][keep], p])
                b = np.vstack([p[1:][keep], p])  # the points themselves as zero-length segments
            else:
                a = b = p
            self._built = (a, b, cKDTree(0.5 * (a + b)), min(6, len(a)))
        return self._built

    def distance(self, points: FloatArray) -> FloatArray:
        """Distance [m] from points ``(Q, 2)`` to the nearest segment."""
        from hinav.core.geometry import point_segment_distance

        a, b, tree, k = self._build()
        q = np.asarray(points, dtype=float)
        _, idx = tree.query(q, k=k)
        idx = np.asarray(idx).reshape(len(q), -1)
        d = point_segment_distance(q[:, None, :], a[idx], b[idx])
        return np.asarray(d.min(axis=1))


def _groups(points: FloatArray, labels: np.ndarray) -> tuple[np.ndarray, ...]:
    """``points`` ``(P, 2)`` [m] grouped by label, beam order kept within each:
    ``(order, grouped points, each group's start and end in them, its bounding box's
    low and high corners [m])``."""
    order = np.argsort(labels, kind="stable")
    grouped = points[order]
    starts = np.concatenate([[0], np.flatnonzero(np.diff(labels[order])) + 1])
    ends = np.append(starts[1:], len(grouped))
    lo = np.minimum.reduceat(grouped, starts, axis=0)
    hi = np.maximum.reduceat(grouped, starts, axis=0)
    return order, grouped, starts, ends, lo, hi


def pair_clusters(
    points: FloatArray, labels: np.ndarray, distance: float, max_size: float
) -> np.ndarray:
    """``labels`` ``(P,)`` (from :func:`cluster`) with clusters of ``points`` ``(P, 2)``
    [m] joined where two small ones (bounding-box diagonals within ``distance``, one of
    them two points or more) come within ``distance`` [m] of each other and their
    union's diagonal stays within ``max_size`` [m]: a person's two legs.

    Nearest pairs join first (ties in label order); a cluster joined stays joined, so
    three legs' worth of points join only while the union stays small.
    """
    if distance <= 0.0 or len(points) == 0:
        return labels
    order, grouped, starts, ends, lo, hi = _groups(points, labels)
    if len(starts) < 2:
        return labels
    # leg-sized; a pair needs one part seen by two beams or more: lone returns (a wall's
    # sparse samples at a grazing angle) are never joined into something to track
    count = ends - starts
    small = np.flatnonzero(np.hypot(*(hi - lo).T) <= distance)
    if len(small) < 2:
        return labels
    # candidate pairs: bounding boxes closer than the distance (then the points' own)
    gap = np.maximum(
        lo[small, None, :] - hi[None, small, :], lo[None, small, :] - hi[small, None, :]
    )
    box = np.hypot(*np.maximum(gap, 0.0).transpose(2, 0, 1))
    a_idx, b_idx = np.nonzero(np.triu(box <= distance, k=1))
    if not len(a_idx):
        return labels
    pairs = []
    for a, b in zip(small[a_idx].tolist(), small[b_idx].tolist(), strict=True):
        pa, pb = grouped[starts[a] : ends[a]], grouped[starts[b] : ends[b]]
        d = np.hypot(pa[:, None, 0] - pb[None, :, 0], pa[:, None, 1] - pb[None, :, 1])
        gap_ab = float(d.min())
        if gap_ab <= distance and max(count[a], count[b]) >= 2:
            pairs.append((gap_ab, a, b))
    root = list(range(len(starts)))

    def find(i: int) -> int:
        while root[i] != i:
            i = root[i]
        return i

    box_lo, box_hi = lo.copy(), hi.copy()
    for _, a, b in sorted(pairs):
        ra, rb = find(a), find(b)
        if ra == rb:
            continue
        u_lo, u_hi = np.minimum(box_lo[ra], box_lo[rb]), np.maximum(box_hi[ra], box_hi[rb])
        if float(np.hypot(*(u_hi - u_lo))) > max_size:
            continue
        ra, rb = min(ra, rb), max(ra, rb)
        root[rb] = ra
        box_lo[ra], box_hi[ra] = u_lo, u_hi
    group_label = labels[order][starts]  # each group's label
    new = np.array([group_label[find(i)] for i in range(len(starts))], dtype=labels.dtype)
    out = np.empty_like(labels)
    out[order] = np.repeat(new, ends - starts)
    return out


def small_clusters(
    points: FloatArray, labels: np.ndarray, min_points: int, max_size: float
) -> list[FloatArray]:
    """The clusters of ``points`` ``(P, 2)`` [m] (``labels`` ``(P,)`` from :func:`cluster`)
    with at least ``min_points`` points and a bounding-box diagonal of at most
    ``max_size`` [m], in label order, each ``(P_i, 2)`` with its points in beam order."""
    if len(points) == 0:
        return []
    _, grouped, starts, ends, lo, hi = _groups(points, labels)
    extent = hi - lo
    small = (ends - starts >= min_points) & (np.hypot(extent[:, 0], extent[:, 1]) <= max_size)
    return [grouped[a:b] for a, b in zip(starts[small].tolist(), ends[small].tolist(), strict=True)]


@dataclass
class MovingObstacleTracker:
    """Scan-to-scan tracker of small clusters; see the module docstring."""

    config: TrackingConfig = field(default_factory=TrackingConfig)
    tracks: list[Track] = field(default_factory=list)
    time: float | None = None
    history: list[tuple[float, _Surface]] = field(default_factory=list)
    next_ident: int = 0

    def reset(self) -> None:
        self.tracks = []
        self.time = None
        self.history = []
        self.next_ident = 0

    def _old_scan(self, time: float) -> _Surface | None:
        """The stored scan closest to ``baseline`` seconds before ``time``."""
        target = time - self.config.baseline
        old = [(abs(t - target), tree) for t, tree in self.history if t <= target + 1e-9]
        return min(old, key=lambda x: x[0])[1] if old else None

    def update(
        self,
        points: FloatArray,
        time: float,
        origin: FloatArray | None = None,
        max_range: float | None = None,
    ) -> list[Track]:
        """Fold one scan's world-frame points ``(P, 2)`` [m] at ``time`` [s] into the tracks.

        Args:
            points: Hit points in beam order [m].
            time: Scan time [s].
            origin: ``(2,)`` sensor position [m]; with ``max_range``, hits at the edge of
                the range are dropped (they slide along surfaces as the robot moves).
            max_range: The lidar's range [m].
        """
        cfg = self.config
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if origin is not None and max_range is not None and len(pts):
            near = (
                np.linalg.norm(pts - np.asarray(origin)[:2], axis=1) < max_range - cfg.range_margin
            )
            pts = pts[near]
        dt = None if self.time is None else time - self.time
        self.time = time
        old_scan = self._old_scan(time)
        if len(pts):
            self.history.append((time, _Surface(pts, cfg.cluster_distance)))
        self.history = [(t, tree) for t, tree in self.history if time - t <= 2.0 * cfg.baseline]
        labels = pair_clusters(
            pts, cluster(pts, cfg.cluster_distance), cfg.pair_distance, cfg.max_size
        )
        clusters = small_clusters(pts, labels, cfg.min_points, cfg.max_size)
        centroids = np.array([c.mean(axis=0) for c in clusters]).reshape(-1, 2)
        new_tracks: list[Track] = []
        used: set[int] = set()
        if self.tracks and len(centroids) and dt is not None and dt > 0:
            old = np.array([t.centroid + t.velocity * (time - t.seen_at) for t in self.tracks])
            d = np.linalg.norm(centroids[:, None, :] - old[None, :, :], axis=2)
            # an established track wins a near tie against one just started (a cluster that
            # split for a scan, by a dropped beam, and joins again)
            young = np.array([t.age < cfg.min_age for t in self.tracks])
            d = d + np.where(young, 0.5 * cfg.cluster_distance, 0.0)[None, :]
            taken = np.zeros(len(old), dtype=bool)
            for i in np.argsort(d.min(axis=1)):
                j = int(np.argmin(np.where(taken, np.inf, d[i])))
                if d[i, j] > cfg.gate or j in used:
                    continue
                used.add(j)
                taken[j] = True
                prev = self.tracks[j]
                box = np.ptp(clusters[i], axis=0)
                extent = max(prev.extent, float(np.hypot(box[0], box[1])))
                measured = (centroids[i] - prev.centroid) / max(time - prev.seen_at, dt)
                n_new, n_old = len(clusters[i]), len(prev.points)
                shift = float(np.hypot(*(centroids[i] - prev.centroid - prev.velocity * dt)))
                resized = (
                    max(n_new, n_old) > 1.6 * min(n_new, n_old)
                    and abs(n_new - n_old) >= cfg.min_points
                    and shift > 0.5 * cfg.cluster_distance
                )  # two clusters merged, or one split: the centroid jumps as the size does
                jumped = resized or float(np.hypot(*measured)) > cfg.max_speed
                keep = max(cfg.trail, cfg.memory)
                trail = prev.trail[_recent(prev.trail, time, keep) :]
                trail.append((time, centroids[i]))
                fit_from = time if jumped else prev.fit_from
                if jumped:  # merged with or split from another cluster: not a measurement
                    vel = prev.velocity.copy()
                    moving_for = prev.moving_for
                else:
                    fitted = _fitted_velocity(trail, time, fit_from, cfg.velocity_window)
                    if fitted is None:
                        fitted = cfg.smoothing * measured + (1.0 - cfg.smoothing) * prev.velocity
                    vel = fitted
                    moving = float(np.hypot(*vel)) >= cfg.min_speed
                    if moving and old_scan is not None:
                        d_old = old_scan.distance(clusters[i])
                        moving = bool(np.mean(d_old > cfg.displacement) >= 0.5)
                    moving_for = prev.moving_for + 1 if moving else 0
                # moving consistently counts once it has also gone farther than its size
                # (checked beside the count, so a fast person is not found later for it)
                travelled = True
                if cfg.travel_window > 0.0:
                    start = _recent(trail, time, cfg.travel_window + 1e-9)
                    since = [c for _, c in trail[_since(trail, start, fit_from - 1e-9) :]]
                    away = np.asarray(since) - centroids[i]
                    travel = float(np.max(np.hypot(away[:, 0], away[:, 1])))
                    travelled = travel > extent + cfg.displacement
                moved_at = prev.moved_at
                if prev.age + 1 >= cfg.min_age and moving_for >= cfg.min_age - 1 and travelled:
                    moved_at = time
                new_tracks.append(
                    Track(
                        centroid=centroids[i],
                        velocity=vel,
                        points=clusters[i],
                        age=prev.age + 1,
                        moving_for=moving_for,
                        trail=trail,
                        moved_at=moved_at,
                        seen_at=time,
                        fit_from=fit_from,
                        ident=prev.ident,
                        extent=extent,
                    )
                )
                clusters[i] = np.zeros((0, 2))  # matched
        for c in clusters:
            if len(c):
                centroid = c.mean(axis=0)
                new_tracks.append(
                    Track(
                        centroid=centroid,
                        velocity=np.zeros(2),
                        points=c,
                        trail=[(time, centroid)],
                        seen_at=time,
                        ident=self.next_ident,
                        extent=float(np.hypot(*np.ptp(c, axis=0))),
                    )
                )
                self.next_ident += 1
        # a moving track that was not seen this scan (occluded, merged with a wall, a
        # dropped scan) is kept for ``memory`` seconds: where it has been is still worth
        # keeping off; for ``coast`` seconds it is predicted to walk on
        for j, t in enumerate(self.tracks):
            if j not in used and t.moved_at is not None and time - t.moved_at <= cfg.memory:
                if time - t.seen_at > cfg.coast + 1e-9:
                    t.velocity = np.zeros(2)
                new_tracks.append(t)
        self.tracks = new_tracks
        return self.moving()

    def moving(self) -> list[Track]:
        """Tracks that moved consistently (old and fast enough) within the last ``memory`` s.

        A person who stops to turn round stays a moving obstacle for ``memory`` seconds.
        """
        now = self.time if self.time is not None else 0.0
        return [
            t
            for t in self.tracks
            if t.moved_at is not None and now - t.moved_at <= self.config.memory
        ]

    def predicted_points(self, skip: Collection[int] = ()) -> FloatArray:
        """Moving clusters' points swept along their velocity over the horizon and placed
        along their trail ``(Q, 2)``, but for the tracks whose ``ident`` is in ``skip``."""
        cfg = self.config
        out: list[FloatArray] = []
        for t in self.moving():
            if t.ident in skip:
                continue
            points = t.points
            if self.time is not None and t.seen_at < self.time:
                out.append(t.points)  # not seen now: keep its last points
                points = t.points + t.velocity * (self.time - t.seen_at)  # coasting
            travel = t.speed * cfg.horizon
            n = max(int(np.ceil(travel / cfg.sweep_step)), 1)
            shifts = np.linspace(0.0, cfg.horizon, n + 1)[1:, None] * t.velocity[None, :]
            out.append((points[None, :, :] + shifts[:, None, :]).reshape(-1, 2))
            now = self.time if self.time is not None else t.seen_at
            recent = [c for tt, c in t.trail if now - tt <= cfg.memory]
            if len(recent) > 1:
                past = np.array(recent)
                offsets = past[_spaced(past, cfg.sweep_step)] - t.centroid
                out.append((t.points[None, :, :] + offsets[:, None, :]).reshape(-1, 2))
        return np.vstack(out) if out else np.zeros((0, 2))


def _spaced(points: FloatArray, spacing: float) -> list[int]:
    """Indices of a thinned polyline ``(N, 2)`` [m]: the first point, then each point at
    least ``spacing`` [m] from the last one kept (plain floats: the loop is sequential)."""
    xy = points.tolist()
    keep = [0]
    kx, ky = xy[0]
    for i in range(1, len(xy)):
        dx, dy = xy[i][0] - kx, xy[i][1] - ky
        if math.sqrt(dx * dx + dy * dy) >= spacing:
            keep.append(i)
            kx, ky = xy[i]
    return keep
