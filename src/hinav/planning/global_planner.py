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
touched grid corner too. The result is resampled every ``spacing`` metres; if a sample were
ever to fall in a blocked cell, the raw polyline is resampled instead.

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

LethalCost = Annotated[int, Strict(), Field(ge=1, le=LETHAL)]

_SAME_POINT = 1e-9  # [m] start and goal closer than this coincide
_TOUCH = 1e-6  # [cells] offset used to find the cells around a touched grid line or corner
_COST_SLACK = 1e-9  # [m] tolerance when comparing traversal costs of two pieces of path
_FAN = 16  # shortcut candidates tried at once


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
    graph = _build_graph(
        ~_blocked_mask(costmap, cfg), penalty, costmap.resolution, cfg.connectivity
    )
    source, target = sr * w + sc, gr * w + gc
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    if not np.isfinite(dist[target]):
        raise PlanningError(f"no path from start {_fmt(s)} to goal {_fmt(g)}")
    chain = [int(target)]
    while chain[-1] != source:
        chain.append(int(pred[chain[-1]]))
    nodes = np.array(chain[::-1], dtype=np.int64)
    cells = np.stack([nodes // w, nodes % w], axis=1)
    return GridPlan(cells=cells, cost=float(dist[target]), points=_raw_points(costmap, cells, s, g))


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


# --------------------------------------------------------------------------- segments


def _crossings(ua: FloatArray, ub: FloatArray) -> tuple[IntArray, FloatArray]:
    """Segment indices and parameters ``t`` in (0, 1] where ``u`` crosses an integer."""
    fa, fb = np.floor(ua), np.floor(ub)
    count = np.abs(fb - fa).astype(np.int64)
    seg = np.repeat(np.arange(len(ua)), count)
    first = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
    j = np.arange(int(count.sum())) - np.repeat(first, count)
    up = ub[seg] > ua[seg]
    k = np.where(up, fa[seg] + 1 + j, fa[seg] - j)
    t = (k - ua[seg]) / (ub[seg] - ua[seg])
    return seg, np.asarray(t)


def _evaluate_segments(
    costmap: Costmap,
    blocked: BoolArray,
    penalty: FloatArray | None,
    a: FloatArray,
    b: FloatArray,
    *,
    peak: bool = True,
) -> tuple[BoolArray, FloatArray, IntArray]:
    """Trace segments ``a -> b`` ``(M, 2)`` [m] through the grid.

    Returns:
        ``(hits (M,), cost (M,) [m], peak (M,))``: whether a segment enters or touches a
        blocked (or off-map) cell, its traversal cost ``integral penalty ds`` (its length
        if ``penalty`` is ``None``), and the highest cell cost it enters or touches (zeros
        unless ``peak``).
    """
    m = len(a)
    h, w = costmap.shape
    res = costmap.resolution
    ox, oy = costmap.origin
    ua, va = (a[:, 0] - ox) / res, (a[:, 1] - oy) / res
    ub, vb = (b[:, 0] - ox) / res, (b[:, 1] - oy) / res
    seg_x, t_x = _crossings(ua, ub)
    seg_y, t_y = _crossings(va, vb)
    ids = np.arange(m)
    seg = np.concatenate([ids, ids, seg_x, seg_y])
    t = np.concatenate([np.zeros(m), np.ones(m), t_x, t_y])
    # four runs each sorted by (segment, t): a stable sort merges them in linear time
    order = np.argsort(2.0 * seg + t, kind="stable")
    seg, t = seg[order], t[order]
    same = seg[:-1] == seg[1:]
    p_seg = seg[:-1][same]
    t0, t1 = t[:-1][same], t[1:][same]
    tm = 0.5 * (t0 + t1)
    du, dv = ub - ua, vb - va
    # cells of the pieces between crossings, and the cells around each crossing point
    pu = ua[p_seg] + tm * du[p_seg]
    pv = va[p_seg] + tm * dv[p_seg]
    cu = ua[seg] + t * du[seg]
    cv = va[seg] + t * dv[seg]
    touch_u = np.concatenate([cu - _TOUCH, cu - _TOUCH, cu + _TOUCH, cu + _TOUCH])
    touch_v = np.concatenate([cv - _TOUCH, cv + _TOUCH, cv - _TOUCH, cv + _TOUCH])
    all_u = np.concatenate([pu, touch_u])
    all_v = np.concatenate([pv, touch_v])
    all_seg = np.concatenate([p_seg, np.tile(seg, 4)])
    col = np.floor(all_u).astype(np.int64)
    row = np.floor(all_v).astype(np.int64)
    inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
    bad = ~inside
    bad[inside] = blocked[row[inside], col[inside]]
    hits = np.bincount(all_seg[bad], minlength=m) > 0
    highest = np.zeros(m, dtype=np.int64)
    if peak:
        np.maximum.at(highest, all_seg[inside], costmap.costs[row[inside], col[inside]])
    n_pieces = len(p_seg)
    piece_pen = np.ones(n_pieces)
    if penalty is not None:
        ok = inside[:n_pieces]
        piece_pen[ok] = penalty[row[:n_pieces][ok], col[:n_pieces][ok]]
    seg_len = np.linalg.norm(b - a, axis=1)
    cost = np.bincount(p_seg, weights=(t1 - t0) * seg_len[p_seg] * piece_pen, minlength=m)
    return np.asarray(hits), np.asarray(cost), highest


# --------------------------------------------------------------------------- smoothing


def _shortcut(
    costmap: Costmap, blocked: BoolArray, penalty: FloatArray, pts: FloatArray
) -> FloatArray:
    """Greedy line-of-sight shortcuts that never raise the traversal cost.

    From each kept vertex ``i``, the next kept vertex is a far ``j`` whose segment ``i -> j``
    is acceptable (enters no blocked cell, costs no more than the polyline from ``i`` to
    ``j``): the search tries ``_FAN`` candidates at once, keeps the farthest acceptable one
    and refines between it and the next candidate (``i + 1`` is always acceptable).
    """
    n = len(pts)
    if n <= 2:
        return pts
    _, raw, _ = _evaluate_segments(costmap, blocked, penalty, pts[:-1], pts[1:], peak=False)
    cum = np.concatenate([[0.0], np.cumsum(raw)])

    def acceptable(i: int, js: IntArray) -> BoolArray:
        a = np.broadcast_to(pts[i], (len(js), 2))
        hit, cost, _ = _evaluate_segments(costmap, blocked, penalty, a, pts[js], peak=False)
        return np.asarray(~hit & (cost <= cum[js] - cum[i] + _COST_SLACK))

    keep = [0]
    i = 0
    while i < n - 1:
        lo, hi = i + 1, n - 1  # lo is acceptable; look for a farther one up to hi
        while hi > lo:
            js = np.unique(np.linspace(lo + 1, hi, min(_FAN, hi - lo)).round().astype(np.int64))
            ok = acceptable(i, js)
            if not ok.any():
                hi = int(js[0]) - 1
                continue
            best = int(np.flatnonzero(ok)[-1])
            lo = int(js[best])
            hi = int(js[best + 1]) - 1 if best + 1 < len(js) else lo
        keep.append(lo)
        i = lo
    return np.asarray(pts[keep])


def _round_corners(
    costmap: Costmap,
    blocked: BoolArray,
    pts: FloatArray,
    generations: int,
    cost_limit: int,
) -> FloatArray:
    """Symmetric Chaikin corner cutting, checked against the costmap.

    A corner ``c`` between neighbours ``p`` and ``n`` is replaced by the two points at
    distance ``f * min(|p - c|, |n - c|)`` from it along its two segments (``f = 1/4`` at
    first, so that two cuts never overlap on a segment). The cut is accepted if it enters no
    blocked cell and no cell costlier than both ``cost_limit - 1`` and the costliest cell of
    the two pieces it replaces; otherwise ``f`` halves and the corner is tried again, down
    to an eighth of a cell. Each original corner is cut at most ``generations`` times deep.
    """
    n = len(pts)
    frac = np.full(n, 0.25)
    depth = np.zeros(n, dtype=np.int64)
    min_cut = costmap.resolution / 8.0
    for _ in range(4 * generations):
        n = len(pts)
        active = (frac > 0) & (depth < generations)
        active[0] = active[-1] = False
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        prev, corner, nxt = pts[idx - 1], pts[idx], pts[idx + 1]
        to_prev, to_next = prev - corner, nxt - corner
        len_prev = np.linalg.norm(to_prev, axis=1)
        len_next = np.linalg.norm(to_next, axis=1)
        cross = to_prev[:, 0] * to_next[:, 1] - to_prev[:, 1] * to_next[:, 0]
        straight = np.abs(cross) <= 1e-3 * len_prev * len_next  # under ~0.06 deg of turn
        cut_len = frac[idx] * np.minimum(len_prev, len_next)
        q_in = corner + (cut_len / len_prev)[:, None] * to_prev
        q_out = corner + (cut_len / len_next)[:, None] * to_next
        k = len(idx)
        hits, _, peak = _evaluate_segments(
            costmap,
            blocked,
            None,
            np.vstack([q_in, q_in, corner]),
            np.vstack([q_out, corner, q_out]),
        )
        allowed = np.maximum(np.maximum(peak[k : 2 * k], peak[2 * k :]), cost_limit - 1)
        accept = ~hits[:k] & (peak[:k] <= allowed) & ~straight
        retry = ~accept & ~straight & (0.5 * cut_len >= min_cut)
        frac[idx[~accept]] = np.where(retry[~accept], 0.5 * frac[idx[~accept]], 0.0)
        if not accept.any():
            continue
        split = np.zeros(n, dtype=bool)
        split[idx[accept]] = True
        count = np.where(split, 2, 1)
        new_pts = np.repeat(pts, count, axis=0)
        new_frac = np.repeat(frac, count)
        new_depth = np.repeat(depth, count)
        first = np.cumsum(count) - count  # position of each old vertex in the new arrays
        at = first[idx[accept]]
        new_pts[at] = q_in[accept]
        new_pts[at + 1] = q_out[accept]
        new_frac[at] = new_frac[at + 1] = 0.25
        new_depth[at] = new_depth[at + 1] = depth[idx[accept]] + 1
        pts, frac, depth = new_pts, new_frac, new_depth
    return pts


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
    pts = _shortcut(costmap, blocked, penalty, raw)
    limit = cfg.smoothing_cost_limit
    if limit is None:
        limit = max(costmap.circumscribed_cost, 1)
    pts = _round_corners(costmap, blocked, pts, cfg.smoothing_iterations, limit)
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
    hits, cost, _ = _evaluate_segments(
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
