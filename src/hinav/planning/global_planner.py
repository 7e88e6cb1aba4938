"""Global path planning on an inflated costmap: optimal grid search, then smoothing.

**Search.** Cells are the nodes of an 8-connected (or 4-connected) graph. A step from cell
``u`` to a neighbour ``v`` costs, as in nav2's Smac 2D planner (``Node2D::getTraversalCost``),

    length(u, v) * (1 + cost_weight * cost(v) / 252)            [m]

with ``length`` the distance between the cell centres (``resolution`` or
``sqrt(2) * resolution``). Cells whose cost is at least ``lethal_cost`` (253, inscribed, by
default) are not traversable, nor unknown cells (255, which cost 255 / 252 like in Smac)
unless ``allow_unknown``; a diagonal step also needs both cells it squeezes between to be
traversable (no corner cutting), so the segment between the two centres never touches a
blocked cell. The search is an exact single-source Dijkstra
(``scipy.sparse.csgraph.dijkstra``, compiled) over the whole graph, built in CSR form with
vectorised numpy: it returns a minimum-cost cell path, of the same cost as an A* with the
admissible octile heuristic would. (``hinav perf`` times it, ``global_plan_1000``.)

**Smoothing.** The raw polyline (start, cell centres, goal) is first shortened by greedy
line-of-sight shortcuts: a shortcut is taken only if it enters no blocked cell and its
traversal cost ``integral (1 + cost_weight * cost / 252) ds`` is not larger than that of the
polyline it replaces, so the shortcuts never raise the planner's objective and keep the
clearance the search chose. Its corners are then rounded by a symmetric Chaikin scheme
(each corner replaced by two points on its segments, recursively): a cut may not enter a
blocked cell, nor a cell that is costlier than every cell of the pieces it replaces and at
or above ``smoothing_cost_limit`` (by default the circumscribed cost, so that corners of a
polygon robot's path are not rounded into cells where it might collide at some heading); a
refused cut is retried smaller.
Segments are traced exactly through the cells they cross, counting the cells around a
touched grid corner too (:mod:`hinav.planning.smoothing`). The result is resampled every
``spacing`` metres; if a sample were ever to fall in a blocked cell, the raw polyline is
resampled instead.

**Footprints.** The search treats the robot as its centre on the inflated map (nav2's
NavFn and Smac 2D do the same): a circle robot is collision-free wherever the cost is below
253. A polygon robot may still touch an obstacle, depending on its heading, where the cost is
at or above :attr:`~hinav.planning.costmap.Costmap.circumscribed_cost`; set ``lethal_cost``
to that value for a path that is safe at every heading, or leave the heading-dependent check
to the local planner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, Strict
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from hinav._types import BoolArray, FloatArray, IntArray
from hinav.config import Bool, Config, NonNegFloat, NonNegInt, PosFloat
from hinav.core.compiled import load_kernels
from hinav.core.models import Footprint
from hinav.core.path import Path
from hinav.core.world import OccupancyGrid
from hinav.errors import PlanningError
from hinav.planning.costmap import (
    INSCRIBED,
    LETHAL,
    MAX_NON_OBSTACLE,
    NO_INFORMATION,
    Costmap,
    InflationConfig,
    inflate,
    inflation_cost,
)
from hinav.planning.smoothing import evaluate_segments, round_corners, shortcut

LethalCost = Annotated[int, Strict(), Field(ge=1, le=LETHAL)]

_SAME_POINT = 1e-9  # [m] start and goal closer than this coincide


class GlobalPlannerConfig(Config):
    """Global planner parameters."""

    allow_unknown: Bool = Field(
        True, description="Whether unknown (255) cells may be traversed, like nav2's Smac [-]."
    )
    cost_weight: NonNegFloat = Field(
        2.0,
        description="Weight of the normalised cell cost (cost / 252) in the step cost "
        "length * (1 + cost_weight * cost / 252); nav2 Smac's cost_travel_multiplier [-].",
    )
    lethal_cost: LethalCost = Field(
        INSCRIBED,
        description="Cells with at least this cost are not traversable (253: the robot's "
        "centre would be within its inscribed radius of an obstacle) [cost 1..254].",
    )
    connectivity: Literal[4, 8] = Field(8, description="Grid neighbourhood, 4 or 8 [-].")
    search: Literal["dijkstra", "astar"] = Field(
        "dijkstra",
        description="dijkstra: scipy's over the whole graph; astar: the compiled A* with "
        "the octile heuristic, expanding only towards the goal (the same cost, ties may "
        "differ; dijkstra without numba) [-].",
    )
    smooth: Bool = Field(True, description="Shorten and smooth the grid path [-].")
    smoothing_iterations: NonNegInt = Field(
        4, description="Depth of Chaikin corner cutting after the shortcuts (0: none) [-]."
    )
    smoothing_cost_limit: LethalCost | None = Field(
        None,
        description="Corner cuts may enter cells below this cost, or as costly as the cells "
        "they replace; None: the costmap's circumscribed cost (253 for a circle robot) "
        "[cost 1..254].",
    )
    spacing: PosFloat = Field(0.05, description="Spacing of the output path's points [m].")


@dataclass(frozen=True)
class GridPlan:
    """The optimal cell path found by the search.

    Attributes:
        cells: ``(K, 2)`` ``(row, col)`` indices from the start cell to the goal cell.
        cost: Its cost ``sum length * (1 + cost_weight * cost / 252)`` [m].
        points: ``(M, 2)`` [m] the raw polyline: start, the inner cell centres, goal.
    """

    cells: IntArray
    cost: float
    points: FloatArray

    @property
    def length(self) -> float:
        """Length [m] of :attr:`points`."""
        return float(np.sum(np.linalg.norm(np.diff(self.points, axis=0), axis=1)))


# --------------------------------------------------------------------------- search


def _offsets(connectivity: int) -> list[tuple[int, int]]:
    axis = [(-1, 0), (0, -1), (0, 1), (1, 0)]
    if connectivity == 4:
        return axis
    return [*axis, (-1, -1), (-1, 1), (1, -1), (1, 1)]


def _blocked_mask(costmap: Costmap, config: GlobalPlannerConfig) -> BoolArray:
    """``(H, W)`` cells the search may not enter."""
    c = costmap.costs
    unknown = c == NO_INFORMATION
    blocked = (c >= config.lethal_cost) & ~unknown
    if not config.allow_unknown:
        blocked |= unknown
    return np.asarray(blocked)


def _penalty(costmap: Costmap, config: GlobalPlannerConfig) -> FloatArray:
    """``(H, W)`` per-metre traversal cost ``1 + cost_weight * cost / 252`` [-]."""
    return np.asarray(1.0 + config.cost_weight * costmap.costs.astype(float) / MAX_NON_OBSTACLE)


def _build_graph(
    free: BoolArray, penalty: FloatArray, resolution: float, connectivity: int
) -> csr_matrix:
    """The directed cell graph: edge ``u -> v`` weighs ``length * penalty[v]`` [m].

    Candidate edges are laid out ``(H * W, n_dir)``, i.e. grouped by source cell as CSR
    wants them; one mask drops the invalid ones.
    """
    h, w = free.shape
    offsets = _offsets(connectivity)
    n_dir = len(offsets)
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = free

    def shifted(dr: int, dc: int) -> BoolArray:
        return pad[1 + dr : h + 1 + dr, 1 + dc : w + 1 + dc]

    edges = []
    for dr, dc in offsets:
        edge = free & shifted(dr, dc)
        if dr and dc:  # no corner cutting
            edge &= shifted(dr, 0) & shifted(0, dc)
        edges.append(edge)
    ok = np.stack(edges, axis=-1).reshape(-1)
    index_type = np.int32 if 2 * h * w < np.iinfo(np.int32).max else np.int64
    step = np.array([dr * w + dc for dr, dc in offsets], dtype=index_type)
    dst = (np.arange(h * w, dtype=index_type)[:, None] + step).reshape(-1)[ok]
    direction = np.broadcast_to(np.arange(n_dir, dtype=np.int8), (h * w, n_dir)).reshape(-1)[ok]
    length = resolution * np.hypot(*np.array(offsets, dtype=float).T)
    weight = penalty.reshape(-1)[dst]
    weight *= length[direction]
    indptr = np.zeros(h * w + 1, dtype=index_type)
    np.cumsum(np.count_nonzero(ok.reshape(h * w, n_dir), axis=1), out=indptr[1:])
    return csr_matrix((weight, dst, indptr), shape=(h * w, h * w))


def _fmt(p: FloatArray) -> str:
    return f"({p[0]:.3f}, {p[1]:.3f})"


def _check_endpoint(
    costmap: Costmap, point: FloatArray, name: str, config: GlobalPlannerConfig
) -> tuple[int, int]:
    row, col = costmap.world_to_cell(point)
    r, c = int(row), int(col)
    if not bool(costmap.in_bounds(r, c)):
        x0, y0, x1, y1 = costmap.extent
        raise PlanningError(
            f"{name} {_fmt(point)} is outside the map [{x0:.3f}, {x1:.3f}] x [{y0:.3f}, {y1:.3f}]"
        )
    cost = int(costmap.costs[r, c])
    if cost == NO_INFORMATION and not config.allow_unknown:
        raise PlanningError(f"{name} {_fmt(point)} is in unknown space (allow_unknown is false)")
    if cost != NO_INFORMATION and cost >= config.lethal_cost:
        raise PlanningError(f"{name} {_fmt(point)} is in an obstacle (cost {cost})")
    return r, c


def _as_point(p: FloatArray, name: str) -> FloatArray:
    a = np.asarray(p, dtype=float).reshape(-1)
    if a.shape[0] not in (2, 3) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite (2,) position or (3,) pose, got {p!r}")
    return np.asarray(a[:2])


def plan_grid_path(
    costmap: Costmap,
    start: FloatArray,
    goal: FloatArray,
    config: GlobalPlannerConfig | None = None,
) -> GridPlan:
    """The minimum-cost cell path from the start's cell to the goal's cell.

    Args:
        costmap: The inflated costmap.
        start: ``(2,)`` [m] (a ``(3,)`` pose's heading is ignored).
        goal: ``(2,)`` [m].
        config: Planner parameters; defaults if ``None``.

    Returns:
        The :class:`GridPlan`.

    Raises:
        PlanningError: The start or goal is outside the map, blocked, or unreachable.
    """
    cfg = config if config is not None else GlobalPlannerConfig()
    s = _as_point(start, "start")
    g = _as_point(goal, "goal")
    sr, sc = _check_endpoint(costmap, s, "start", cfg)
    gr, gc = _check_endpoint(costmap, g, "goal", cfg)
    w = costmap.shape[1]
    penalty = _penalty(costmap, cfg)
    if (sr, sc) == (gr, gc):
        cells = np.array([[sr, sc]], dtype=np.int64)
        return GridPlan(cells=cells, cost=0.0, points=_raw_points(costmap, cells, s, g))
    source, target = sr * w + sc, gr * w + gc
    free = ~_blocked_mask(costmap, cfg)
    kernels = load_kernels("hinav.planning.grid_kernels") if cfg.search == "astar" else None
    if kernels is not None:
        cost, pred = kernels.astar_grid(
            free, penalty, float(costmap.resolution), cfg.connectivity == 8, source, target
        )
    else:
        graph = _build_graph(free, penalty, costmap.resolution, cfg.connectivity)
        dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
        cost = dist[target]
    if not np.isfinite(cost):
        raise PlanningError(f"no path from start {_fmt(s)} to goal {_fmt(g)}")
    chain = [int(target)]
    while chain[-1] != source:
        chain.append(int(pred[chain[-1]]))
    nodes = np.array(chain[::-1], dtype=np.int64)
    cells = np.stack([nodes // w, nodes % w], axis=1)
    return GridPlan(cells=cells, cost=float(cost), points=_raw_points(costmap, cells, s, g))


def _raw_points(
    costmap: Costmap, cells: IntArray, start: FloatArray, goal: FloatArray
) -> FloatArray:
    """Start, the centres of the inner cells, goal; consecutive duplicates dropped."""
    inner = costmap.cell_centers(cells[1:-1, 0], cells[1:-1, 1]).reshape(-1, 2)
    pts = np.vstack([start[None], inner, goal[None]])
    return _dedupe(pts)


def _dedupe(pts: FloatArray) -> FloatArray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > _SAME_POINT])
    return np.asarray(pts[keep])


def _samples_ok(costmap: Costmap, blocked: BoolArray, path: Path) -> bool:
    row, col = costmap.world_to_cell(path.points)
    inside = costmap.in_bounds(row, col)
    return bool(inside.all() and not blocked[row, col].any())


def _resample(points: FloatArray, spacing: float, start: FloatArray, goal: FloatArray) -> Path:
    pts = Path(points).resample(spacing).points.copy()
    pts[0], pts[-1] = start, goal
    return Path(pts)


def plan_path(
    costmap: Costmap,
    start: FloatArray,
    goal: FloatArray,
    config: GlobalPlannerConfig | None = None,
) -> Path:
    """Plan a collision-free world-frame path from ``start`` to ``goal``.

    Args:
        costmap: The inflated costmap.
        start: ``(2,)`` [m] (a ``(3,)`` pose's heading is ignored).
        goal: ``(2,)`` [m].
        config: Planner parameters; defaults if ``None``.

    Returns:
        A :class:`~hinav.core.path.Path` sampled every ``spacing`` [m] (or closer), whose
        first point is ``start`` and last point is ``goal`` exactly.

    Raises:
        PlanningError: The start or goal is outside the map, in an obstacle (or in unknown
            space with ``allow_unknown`` false), no path exists, or start and goal coincide
            (a path needs two distinct points).
    """
    cfg = config if config is not None else GlobalPlannerConfig()
    s = _as_point(start, "start")
    g = _as_point(goal, "goal")
    plan = plan_grid_path(costmap, s, g, cfg)
    if np.linalg.norm(g - s) <= _SAME_POINT:
        raise PlanningError(f"start {_fmt(s)} and goal {_fmt(g)} coincide: nothing to plan")
    raw = plan.points
    if not cfg.smooth:
        return _resample(raw, cfg.spacing, s, g)
    blocked = _blocked_mask(costmap, cfg)
    penalty = _penalty(costmap, cfg)
    pts = shortcut(costmap, blocked, penalty, raw)
    limit = cfg.smoothing_cost_limit
    if limit is None:
        limit = max(costmap.circumscribed_cost, 1)
    pts = round_corners(costmap, blocked, pts, cfg.smoothing_iterations, limit)
    path = _resample(pts, cfg.spacing, s, g)
    if _samples_ok(costmap, blocked, path):
        return path
    return _resample(raw, cfg.spacing, s, g)  # pragma: no cover - safety net


def traversal_cost(
    costmap: Costmap, points: FloatArray, config: GlobalPlannerConfig | None = None
) -> tuple[bool, float]:
    """Whether the polyline ``points`` ``(M, 2)`` [m] enters a cell the planner may not
    (or leaves the map), and its traversal cost ``integral (1 + cost_weight * cost / 252)
    ds`` [m], the planner's objective (a lone point: ``(False, 0.0)``)."""
    cfg = config if config is not None else GlobalPlannerConfig()
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return False, 0.0
    hits, cost, _ = evaluate_segments(
        costmap, _blocked_mask(costmap, cfg), _penalty(costmap, cfg), pts[:-1], pts[1:], peak=False
    )
    return bool(hits.any()), float(cost.sum())


def plan_global_path(
    grid: OccupancyGrid,
    footprint: Footprint,
    start: FloatArray,
    goal: FloatArray,
    inflation: InflationConfig | None = None,
    config: GlobalPlannerConfig | None = None,
    *,
    margin: float = 0.0,
) -> Path:
    """Inflate ``grid`` for ``footprint`` and plan from ``start`` to ``goal``, keeping
    ``margin`` [m] from the obstacles where the map allows.

    The local layer treats the global path as blocked wherever the footprint plus its
    safety margin would touch an obstacle (:mod:`hinav.planning.risk`); a path planned
    with only the inscribed radius lethal may pass a door post closer than that, and the
    robot would then never leave avoidance mode there. So with ``margin > 0`` the cells
    whose centre lies within ``inscribed + margin + resolution`` (a path point anywhere in
    a free cell then keeps the margin from the obstacle cell's edge), then within
    ``inscribed + margin``, are made untraversable in turn (``lethal_cost`` at their
    inflation cost); the first tier that has a path wins, else the plain plan (a passage
    narrower than the margin; also where the start or goal cell lies in the band).

    Args:
        grid: The occupancy grid (a map_server map).
        footprint: The robot's outline.
        start: ``(2,)`` [m] or ``(3,)`` pose (x [m], y [m], yaw [rad]); the heading is ignored.
        goal: ``(2,)`` [m] or ``(3,)`` pose.
        inflation: Costmap parameters; nav2's defaults if ``None``.
        config: Planner parameters; defaults if ``None``.
        margin: Clearance to keep where possible [m], e.g. the robot's
            :attr:`~hinav.core.models.Robot.safety_margin` (0: the plain plan).

    Returns:
        The planned :class:`~hinav.core.path.Path` (see :func:`plan_path`).

    Raises:
        PlanningError: When not even the plain plan exists (see :func:`plan_path`).
    """
    return plan_with_margin(inflate(grid, footprint, inflation), start, goal, config, margin)


def plan_with_margin(
    costmap: Costmap,
    start: FloatArray,
    goal: FloatArray,
    config: GlobalPlannerConfig | None = None,
    margin: float = 0.0,
) -> Path:
    """:func:`plan_path` on ``costmap`` keeping ``margin`` [m] from the obstacles where it
    can: the tiers of :func:`plan_global_path` (start and goal: ``(2,)`` [m])."""
    cfg = config if config is not None else GlobalPlannerConfig()
    inscribed = costmap.inscribed_radius
    for extra in (costmap.resolution, 0.0) if margin > 0.0 else ():
        cost = int(
            inflation_cost(
                inscribed + margin + extra,
                inscribed,
                costmap.inflation_radius,
                costmap.cost_scaling_factor,
            )
        )
        if cost < 1 or cost >= cfg.lethal_cost:
            continue  # beyond the inflation radius (no cost to cut at), or no tighter
        try:
            return plan_path(costmap, start, goal, cfg.model_copy(update={"lethal_cost": cost}))
        except PlanningError:
            continue
    return plan_path(costmap, start, goal, cfg)


__all__ = [
    "GlobalPlannerConfig",
    "GridPlan",
    "plan_global_path",
    "plan_grid_path",
    "plan_path",
    "plan_with_margin",
    "traversal_cost",
]
