"""Collision risk on the global path ahead (Algorithm 1, line 3).

The path ahead of the robot's projection, up to a look-ahead arc length, is sampled; at
each sample the robot's footprint (its covering circles, with the path tangent as heading)
is checked against the known obstacles. The path is *blocked* where the clearance is below
the threshold (the safety margin when entering avoidance; margin plus a hysteresis band
when deciding whether the way is clear again).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hinav._types import FloatArray
from hinav.core.path import Path
from hinav.planning.perception import ObstacleView


@dataclass(frozen=True)
class Risk:
    """The verdict on the path ahead.

    Attributes:
        blocked: Whether any sample is closer than the threshold.
        s_blocked: ``(first, last)`` blocked arc lengths [m] (``nan`` when clear); the last
            is the end of the first blocked stretch.
        obstacle: ``(2,)`` nearest obstacle point to the first blocked sample (P_ob), or nan.
        min_clearance: Smallest clearance along the look-ahead [m].
    """

    blocked: bool
    s_blocked: tuple[float, float]
    obstacle: FloatArray
    min_clearance: float


def path_clearance(
    path: Path, s: FloatArray, view: ObstacleView, offsets: FloatArray, radius: float
) -> tuple[FloatArray, FloatArray]:
    """Footprint clearance [m] at path samples and the nearest obstacle point to each.

    Args:
        path: The path.
        s: ``(N,)`` arc lengths [m].
        view: Known obstacles.
        offsets: ``(C, 2)`` covering-circle centres in the body frame [m].
        radius: Covering-circle radius [m].

    Returns:
        ``(clearance (N,) [m], nearest obstacle point (N, 2) [m])``.
    """
    pts, yaw = path.points_and_headings_at(s)
    c, sn = np.cos(yaw), np.sin(yaw)
    cx = pts[:, 0, None] + c[:, None] * offsets[:, 0] - sn[:, None] * offsets[:, 1]
    cy = pts[:, 1, None] + sn[:, None] * offsets[:, 0] + c[:, None] * offsets[:, 1]
    centres = np.stack([cx, cy], axis=-1)  # (N, C, 2)
    d, near = view.nearest(centres)
    best = np.argmin(d, axis=1)
    rows = np.arange(len(s))
    return d[rows, best] - radius, near[rows, best]


@dataclass(frozen=True)
class ClearanceProfile:
    """Footprint clearance along the path ahead, computed once per cycle.

    Attributes:
        s: ``(N,)`` sample arc lengths [m].
        clearance: ``(N,)`` [m].
        nearest: ``(N, 2)`` nearest obstacle point to each sample [m] (nan: the prior map).
    """

    s: FloatArray
    clearance: FloatArray
    nearest: FloatArray


def clearance_profile(
    path: Path,
    s_robot: float,
    view: ObstacleView,
    offsets: FloatArray,
    radius: float,
    *,
    lookahead: float,
    spacing: float = 0.05,
    skip: float = 0.0,
) -> ClearanceProfile:
    """The clearance of the footprint along the path ahead (see :func:`path_clearance`)."""
    lo = min(s_robot + skip, path.length)
    hi = min(s_robot + lookahead, path.length)
    s = np.arange(lo, hi + 1e-9, spacing) if hi > lo else np.array([lo])
    clear, near = path_clearance(path, s, view, offsets, radius)
    return ClearanceProfile(s, clear, near)


def risk_from_profile(
    profile: ClearanceProfile,
    path: Path,
    view: ObstacleView,
    offsets: FloatArray,
    radius: float,
    *,
    threshold: float,
    lookahead: float,
    spacing: float = 0.05,
) -> Risk:
    """The verdict of a clearance profile for one threshold [m]."""
    s, clear, near = profile.s, profile.clearance, profile.nearest
    blocked = clear < threshold
    nan2 = np.array([np.nan, np.nan])
    if not np.any(blocked):
        return Risk(False, (np.nan, np.nan), nan2, float(np.min(clear)))
    first = int(np.argmax(blocked))
    after = np.nonzero(~blocked[first:])[0]
    last = first + (int(after[0]) - 1 if len(after) else len(s) - 1 - first)
    s_last = float(s[last])
    if not len(after):
        # blocked up to the end of the look-ahead: find where it clears further on, within
        # another look-ahead (nothing is known about the path much beyond the sensor)
        end = min(s_last + lookahead, path.length)
        tail = np.arange(s_last, end + 1e-9, spacing)
        if len(tail) > 1:
            c2, _ = path_clearance(path, tail, view, offsets, radius)
            free = np.nonzero(c2 >= threshold)[0]
            s_last = float(tail[free[0]]) if len(free) else end
    obstacle = near[first]
    if not np.all(np.isfinite(obstacle)):
        # nearest obstacle is in the prior map: use the blocked sample itself
        obstacle = path.point_at(s[first])
    return Risk(True, (float(s[first]), s_last), np.asarray(obstacle), float(np.min(clear)))


def evaluate_collision_risk(
    path: Path,
    s_robot: float,
    view: ObstacleView,
    offsets: FloatArray,
    radius: float,
    *,
    lookahead: float,
    threshold: float,
    spacing: float = 0.05,
    skip: float = 0.0,
) -> Risk:
    """Is the global path blocked within ``lookahead`` [m] ahead of ``s_robot`` [m]?

    Args:
        path: The global path.
        s_robot: The robot's arc length [m].
        view: Known obstacles.
        offsets: Covering-circle centres ``(C, 2)`` [m].
        radius: Covering-circle radius [m].
        lookahead: Arc length checked ahead [m].
        threshold: Clearance [m] below which a sample is blocked.
        spacing: Sample spacing [m].
        skip: Arc length right ahead of the robot that is not checked [m].
    """
    profile = clearance_profile(
        path, s_robot, view, offsets, radius, lookahead=lookahead, spacing=spacing, skip=skip
    )
    return risk_from_profile(
        profile,
        path,
        view,
        offsets,
        radius,
        threshold=threshold,
        lookahead=lookahead,
        spacing=spacing,
    )
