"""Segments traced through a costmap's cells, and the global path's smoothing.

The global planner (:mod:`hinav.planning.global_planner`, whose module docstring states
the smoothing's rules) traces straight segments exactly through the cells they cross,
counting the cells around a touched grid corner too (:func:`evaluate_segments`), to take
line-of-sight shortcuts that never raise the traversal cost (:func:`shortcut`) and to
round the corners that are left (:func:`round_corners`). With the compiled kernels on
(:mod:`hinav.core.compiled`) the tracing runs as the loop
:func:`hinav.planning.grid_kernels.trace_segments`, which gives the same floats.
"""

from __future__ import annotations

import numpy as np

from hinav._types import BoolArray, FloatArray, IntArray
from hinav.core.compiled import load_kernels
from hinav.planning.costmap import Costmap

_TOUCH = 1e-6  # [cells] offset used to find the cells around a touched grid line or corner
_COST_SLACK = 1e-9  # [m] tolerance when comparing traversal costs of two pieces of path
_FAN = 16  # shortcut candidates tried at once
_NO_PENALTY = np.ones((1, 1))


# --------------------------------------------------------------------------- segments


def grid_crossings(ua: FloatArray, ub: FloatArray) -> tuple[IntArray, FloatArray]:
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


def evaluate_segments(
    costmap: Costmap,
    blocked: BoolArray,
    penalty: FloatArray | None,
    a: FloatArray,
    b: FloatArray,
    *,
    peak: bool = True,
    stop_at_hit: bool = False,
) -> tuple[BoolArray, FloatArray, IntArray]:
    """Trace segments ``a -> b`` ``(M, 2)`` [m] through the grid.

    Returns:
        ``(hits (M,), cost (M,) [m], peak (M,))``: whether a segment enters or touches a
        blocked (or off-map) cell, its traversal cost ``integral penalty ds`` (its length
        if ``penalty`` is ``None``), and the highest cell cost it enters or touches (zeros
        unless ``peak``). With ``stop_at_hit`` the cost and peak of a segment that hits
        are for no use (the compiled form stops tracing it at the hit).
    """
    m = len(a)
    h, w = costmap.shape
    res = costmap.resolution
    ox, oy = costmap.origin
    ua, va = (a[:, 0] - ox) / res, (a[:, 1] - oy) / res
    ub, vb = (b[:, 0] - ox) / res, (b[:, 1] - oy) / res
    kernels = load_kernels("hinav.planning.grid_kernels") if m else None
    if kernels is not None:
        hits, cost, highest = kernels.trace_segments(
            ua, va, ub, vb, np.linalg.norm(b - a, axis=1), blocked, costmap.costs,
            penalty if penalty is not None else _NO_PENALTY, penalty is not None, _TOUCH,
            stop_at_hit,
        )  # fmt: skip
        return hits, cost, highest if peak else np.zeros(m, dtype=np.int64)
    seg_x, t_x = grid_crossings(ua, ub)
    seg_y, t_y = grid_crossings(va, vb)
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


def shortcut(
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
    _, raw, _ = evaluate_segments(costmap, blocked, penalty, pts[:-1], pts[1:], peak=False)
    cum = np.concatenate([[0.0], np.cumsum(raw)])

    def acceptable(i: int, js: IntArray) -> BoolArray:
        a = np.broadcast_to(pts[i], (len(js), 2))
        hit, cost, _ = evaluate_segments(
            costmap, blocked, penalty, a, pts[js], peak=False, stop_at_hit=True
        )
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


def round_corners(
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
        hits, _, peak = evaluate_segments(
            costmap,
            blocked,
            None,
            np.vstack([q_in, q_in, corner]),
            np.vstack([q_out, corner, q_out]),
            stop_at_hit=True,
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


__all__ = ["evaluate_segments", "grid_crossings", "round_corners", "shortcut"]
