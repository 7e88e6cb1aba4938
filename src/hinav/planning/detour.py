"""Detour: a local path from the grid planner where the DWA finds none (beyond the paper).

The DWA's local paths are greedy: a rollout that heads for the sub-goal wins, so a cluster
of obstacles that must be passed on its far side (a gap too narrow, a pocket at a corner)
leaves every replan failing while the robot stands in front of it. After
``detour_after`` failed replans in a row, the replan asks the grid planner
(:func:`~hinav.planning.global_planner.plan_path`, nav2 Smac 2D's cost) for a path on a
costmap of what the robot knows now: the scan (with the movers' predicted points) and the
prior map, in a window around the robot and a goal on the global path past the blocked
stretch, inflated by the footprint's inscribed radius plus the safety margin. That path
becomes the local path; it is tracked and handed back like the DWA's. Unknown space is
free (nav2's ``allow_unknown``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hinav._types import FloatArray
from hinav.core.path import Path
from hinav.core.world import OccupancyGrid
from hinav.errors import PlanningError
from hinav.planning.costmap import InflationConfig, inflate
from hinav.planning.global_planner import GlobalPlannerConfig, plan_path
from hinav.planning.perception import ObstacleView
from hinav.planning.risk import path_clearance

if TYPE_CHECKING:
    from hinav.planning.layer import HierarchicalPlanner

RESOLUTION = 0.05
"""[m] Cell size of the detour's costmap."""

WINDOW_MARGIN = 2.0
"""[m] The costmap spans the robot and the goal plus this on every side."""


def detour_goal(
    layer: HierarchicalPlanner, view: ObstacleView, s_from: float
) -> tuple[FloatArray, float] | None:
    """The first point [m] of the global path from arc length ``s_from`` [m] on (over 3 m)
    whose footprint clearance is at least the margin plus 5 cm, with its arc length."""
    path = layer.global_path
    s = np.arange(min(s_from, path.length), min(s_from + 3.0, path.length) + 1e-9, 0.1)
    if len(s) == 0:
        return None
    clear, _ = path_clearance(path, s, view, layer.offsets, layer.radius)
    ok = np.nonzero(clear >= layer.margin + 0.05)[0]
    if len(ok) == 0:
        return None
    i = int(ok[0])
    return np.asarray(path.point_at(float(s[i])), dtype=float), float(s[i])


def detour_path(
    layer: HierarchicalPlanner, start: FloatArray, view: ObstacleView, s_from: float
) -> tuple[Path, FloatArray] | None:
    """A grid-planned path from ``start`` ``(2,)`` [m] to the global path past ``s_from``
    [m] (see the module docstring), and its goal; ``None`` when there is none."""
    found = detour_goal(layer, view, s_from)
    if found is None:
        return None
    goal, _ = found
    p0 = np.asarray(start, dtype=float)[:2]
    lo = np.minimum(p0, goal) - WINDOW_MARGIN
    hi = np.maximum(p0, goal) + WINDOW_MARGIN
    shape = np.ceil((hi - lo) / RESOLUTION).astype(int)
    data = np.zeros((int(shape[1]), int(shape[0])), dtype=np.int16)
    pts = np.asarray(view.points, dtype=float).reshape(-1, 2)
    ij = np.floor((pts - lo) / RESOLUTION).astype(np.int64)
    inside = np.all((ij >= 0) & (ij < shape), axis=1)
    data[ij[inside, 1], ij[inside, 0]] = 100
    prior = view.prior
    if prior is not None and prior.has_obstacles:
        cx = lo[0] + (np.arange(shape[0]) + 0.5) * RESOLUTION
        cy = lo[1] + (np.arange(shape[1]) + 0.5) * RESOLUTION
        gx, gy = np.meshgrid(cx, cy)
        d = prior.query(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
        data[d < 0.5 * RESOLUTION] = 100
    grid = OccupancyGrid(data=data, resolution=RESOLUTION, origin=(float(lo[0]), float(lo[1])))
    keep = layer.radius + layer.margin
    costmap = inflate(
        grid,
        layer.robot.footprint,
        InflationConfig(inscribed_radius=keep, inflation_radius=keep + 0.3),
    )
    try:
        path = plan_path(costmap, p0, goal, GlobalPlannerConfig(spacing=0.05))
    except PlanningError:
        return None
    samples = np.arange(0.0, path.length, 0.05)
    clear, _ = path_clearance(path, samples, view, layer.offsets, layer.radius)
    ahead = clear[samples > 0.3]  # the start may lie inside the margin (a stuck robot)
    if len(ahead) and float(np.min(ahead)) < 0.5 * layer.margin:
        return None  # the grid's cells let it graze an obstacle: not a path to hand on
    return path, goal


__all__ = ["RESOLUTION", "WINDOW_MARGIN", "detour_goal", "detour_path"]
