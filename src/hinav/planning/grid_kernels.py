"""Compiled grid searches and segment tracing of the global planner (numba).

Imported only on first use (through :func:`hinav.core.compiled.load_kernels`), compiled
once per machine and cached on disk, like :mod:`hinav.planning.kernels`:

* :func:`astar_grid`: the A* of ``GlobalPlannerConfig(search="astar")``, on the cell
  graph of :func:`hinav.planning.global_planner.plan_grid_path`;
* :func:`trace_segments`: the loop form of
  :func:`hinav.planning.smoothing.evaluate_segments`, operation for operation in the same
  order (the crossings merged in the order of the numpy form's stable sort, the costs
  summed piece by piece as its ``bincount`` does), so that both give the same floats: the
  numpy form stays the reference and the fallback, and the tests compare the two.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)
_inline = numba.njit(cache=True, nogil=True, inline="always")  # helpers: no call overhead


@_inline
def _heap_push(keys: Any, nodes: Any, size: int, key: float, node: int) -> None:  # pragma: no cover
    i = size
    keys[i] = key
    nodes[i] = node
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] < keys[i] or (keys[parent] == keys[i] and nodes[parent] <= nodes[i]):
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        nodes[parent], nodes[i] = nodes[i], nodes[parent]
        i = parent


@_inline
def _heap_pop(keys: Any, nodes: Any, size: int) -> int:  # pragma: no cover - compiled
    """Remove the smallest (key, node) of a heap of ``size``; returns its node."""
    top = nodes[0]
    size -= 1
    keys[0] = keys[size]
    nodes[0] = nodes[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        child = left
        right = left + 1
        if right < size and (
            keys[right] < keys[left] or (keys[right] == keys[left] and nodes[right] < nodes[left])
        ):
            child = right
        if keys[i] < keys[child] or (keys[i] == keys[child] and nodes[i] <= nodes[child]):
            break
        keys[child], keys[i] = keys[i], keys[child]
        nodes[child], nodes[i] = nodes[i], nodes[child]
        i = child
    return int(top)


@_jit
def astar_grid(
    free: Any, penalty: Any, resolution: float, eight: bool, source: int, target: int
) -> Any:  # pragma: no cover - compiled
    """A* from cell ``source`` to ``target`` (row-major indices) of ``(H, W)`` grids.

    The graph of :func:`hinav.planning.global_planner.plan_grid_path`: a step to a
    neighbour ``v`` costs its length [m] times ``penalty[v]`` (>= 1), a diagonal step needs
    both cells it squeezes between free. The heuristic is the octile distance [m], which
    the costs (lengths times at least 1) never undercut, so the path is a minimum-cost one
    like Dijkstra's (ties may be broken otherwise). Returns ``(cost [m], predecessors)``,
    ``cost`` ``inf`` when the target is unreachable.
    """
    h, w = free.shape
    n = h * w
    g = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    cap = 1024
    keys = np.empty(cap)
    nodes = np.empty(cap, dtype=np.int64)
    tr, tc = target // w, target % w
    diag = math.sqrt(2.0) - 1.0
    g[source] = 0.0
    keys[0] = 0.0
    nodes[0] = source
    size = 1
    n_dir = 8 if eight else 4
    drs = (-1, 0, 0, 1, -1, -1, 1, 1)
    dcs = (0, -1, 1, 0, -1, 1, -1, 1)
    while size > 0:
        u = _heap_pop(keys, nodes, size)
        size -= 1
        if done[u]:
            continue
        done[u] = True
        if u == target:
            break
        ur, uc = u // w, u % w
        for k in range(n_dir):
            dr, dc = drs[k], dcs[k]
            vr, vc = ur + dr, uc + dc
            if vr < 0 or vr >= h or vc < 0 or vc >= w or not free[vr, vc]:
                continue
            if dr != 0 and dc != 0:
                if not free[ur + dr, uc] or not free[ur, uc + dc]:
                    continue
                step = resolution * math.sqrt(2.0)
            else:
                step = resolution
            v = vr * w + vc
            if done[v]:
                continue
            cost = g[u] + penalty[vr, vc] * step
            if cost < g[v]:
                g[v] = cost
                pred[v] = u
                ar, ac = abs(tr - vr), abs(tc - vc)
                heur = resolution * (max(ar, ac) + diag * min(ar, ac))
                if size == cap:
                    cap *= 2
                    grown_k = np.empty(cap)
                    grown_n = np.empty(cap, dtype=np.int64)
                    grown_k[:size] = keys[:size]
                    grown_n[:size] = nodes[:size]
                    keys, nodes = grown_k, grown_n
                _heap_push(keys, nodes, size, cost + heur, v)
                size += 1
    return g[target], pred


@_inline
def _crossing_t(ua: float, ub: float, fa: float, j: int) -> float:  # pragma: no cover
    """The ``j``-th parameter where ``u`` crosses an integer going from ``ua`` to ``ub``."""
    k = fa + 1 + j if ub > ua else fa - j
    return (k - ua) / (ub - ua)


@_inline
def _visit(
    u: float, v: float, blocked: Any, costs: Any, out_hit: Any, out_peak: Any, s: int
) -> bool:  # pragma: no cover - compiled
    """Mark the cell holding ``(u, v)`` for segment ``s``; whether it is on the map."""
    h, w = blocked.shape
    col = math.floor(u)
    row = math.floor(v)
    if row < 0 or row >= h or col < 0 or col >= w:
        out_hit[s] = True
        return False
    if blocked[row, col]:
        out_hit[s] = True
    c = costs[row, col]
    if c > out_peak[s]:
        out_peak[s] = c
    return True


@_jit
def trace_segments(
    ua: Any,
    va: Any,
    ub: Any,
    vb: Any,
    seg_len: Any,
    blocked: Any,
    costs: Any,
    penalty: Any,
    use_penalty: bool,
    touch: float,
    stop_at_hit: bool,
) -> Any:  # pragma: no cover - compiled
    """Segments from ``(ua, va)`` to ``(ub, vb)`` in grid units ``(M,)`` (lengths
    ``seg_len`` [m]): ``(hits (M,), cost (M,) [m], peak (M,))`` as
    :func:`hinav.planning.smoothing.evaluate_segments` returns them; with ``stop_at_hit``
    the tracing of a segment stops at its first blocked cell (its cost and peak are then
    those up to there)."""
    m = len(ua)
    hits = np.zeros(m, dtype=np.bool_)
    cost = np.zeros(m)
    peak = np.zeros(m, dtype=np.int64)
    for s in range(m):
        a_u, a_v, b_u, b_v = ua[s], va[s], ub[s], vb[s]
        du, dv = b_u - a_u, b_v - a_v
        fa_u, fa_v = math.floor(a_u), math.floor(a_v)
        nx = int(abs(math.floor(b_u) - fa_u))
        ny = int(abs(math.floor(b_v) - fa_v))
        base = 2.0 * s
        ix = 0
        iy = 0
        end_done = False
        t_prev = 0.0
        first = True
        while True:
            if first:  # the start, key 2 s: first of all at a tie
                t_cur = 0.0
                first = False
            else:
                best = np.inf
                pick = -1
                if not end_done:
                    best = base + 1.0
                    pick = 0
                if ix < nx:
                    tx = _crossing_t(a_u, b_u, fa_u, ix)
                    if base + tx < best:
                        best = base + tx
                        pick = 1
                if iy < ny:
                    ty = _crossing_t(a_v, b_v, fa_v, iy)
                    if base + ty < best:
                        best = base + ty
                        pick = 2
                if pick == -1:
                    break
                if pick == 0:
                    t_cur = 1.0
                    end_done = True
                elif pick == 1:
                    t_cur = _crossing_t(a_u, b_u, fa_u, ix)
                    ix += 1
                else:
                    t_cur = _crossing_t(a_v, b_v, fa_v, iy)
                    iy += 1
                tm = 0.5 * (t_prev + t_cur)
                pu = a_u + tm * du
                pv = a_v + tm * dv
                inside = _visit(pu, pv, blocked, costs, hits, peak, s)
                pen = 1.0
                if use_penalty and inside:
                    pen = penalty[math.floor(pv), math.floor(pu)]
                cost[s] += (t_cur - t_prev) * seg_len[s] * pen
            cu = a_u + t_cur * du
            cv = a_v + t_cur * dv
            _visit(cu - touch, cv - touch, blocked, costs, hits, peak, s)
            _visit(cu - touch, cv + touch, blocked, costs, hits, peak, s)
            _visit(cu + touch, cv - touch, blocked, costs, hits, peak, s)
            _visit(cu + touch, cv + touch, blocked, costs, hits, peak, s)
            if stop_at_hit and hits[s]:
                break  # the caller needs neither its cost nor its peak then
            t_prev = t_cur
    return hits, cost, peak


@_jit
def trace_rays(
    u0: float, v0: float, u1: Any, v1: Any, reach: Any, h: int, w: int, min_range: float
) -> Any:  # pragma: no cover - compiled
    """The cells of an ``(h, w)`` grid that the segments from ``(u0, v0)`` to ``(u1[b],
    v1[b])`` (grid units, ``(B,)``, ``reach`` [m] long) pass through, but each segment's
    last cell, cells it only touches at a corner, cells off the grid, and cells whose piece
    of segment has its middle nearer than ``min_range`` [m]: ``(rows, cols)``, as the
    numpy form in :func:`hinav.planning.rolling_costmap.trace_scan` gives them."""
    fa_u, fa_v = math.floor(u0), math.floor(v0)
    total = 0
    for b in range(len(u1)):
        total += abs(math.floor(u1[b]) - fa_u) + abs(math.floor(v1[b]) - fa_v) + 1
    rows = np.empty(total, dtype=np.int64)
    cols = np.empty(total, dtype=np.int64)
    n = 0
    for b in range(len(u1)):
        ub, vb = u1[b], v1[b]
        nx = abs(math.floor(ub) - fa_u)
        ny = abs(math.floor(vb) - fa_v)
        ix = 0
        iy = 0
        end_done = False
        t_prev = 0.0
        while True:  # the crossings in order along the segment (ties: end, x, y)
            best = np.inf
            pick = -1
            if not end_done:
                best = 1.0
                pick = 0
            if ix < nx:
                tx = _crossing_t(u0, ub, fa_u, ix)
                if tx < best:
                    best = tx
                    pick = 1
            if iy < ny:
                ty = _crossing_t(v0, vb, fa_v, iy)
                if ty < best:
                    best = ty
                    pick = 2
            if pick == -1:
                break
            if pick == 0:
                end_done = True
            elif pick == 1:
                ix += 1
            else:
                iy += 1
            t_cur = best
            if t_cur - t_prev > 1e-12 and t_cur < 1.0:
                tm = 0.5 * (t_prev + t_cur)
                r = math.floor(v0 + tm * (vb - v0))
                c = math.floor(u0 + tm * (ub - u0))
                if 0 <= r < h and 0 <= c < w and tm * reach[b] >= min_range:
                    rows[n] = r
                    cols[n] = c
                    n += 1
            t_prev = t_cur
    return rows[:n], cols[:n]
