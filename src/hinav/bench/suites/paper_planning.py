"""Suite ``paper-planning`` (§4.1, Table 2, Fig. 12): standard vs improved DWA.

Both planners drive the proposed curvature-adaptive MPC on 20 random obstacle fields
along a ~100 m warehouse route (:class:`RandomRouteWorld`, also the worlds of
``paper-tracking``). The report puts our mean path length (over the successful trials)
and success rate beside the paper's Table 2 and judges the two changes the paper quotes:
the proposed DWA's path is 8.58 m shorter and its success rate 35 pp higher.

Trials: the paper's protocol, 20 per method. ``hinav bench all`` is planned to take about
5 minutes on 2 cores: a 100 m route at v_max = 0.3 m/s is 333 s simulated, about 3400
control cycles at 10 Hz (more when the robot slows down to avoid obstacles), so the route
suites dominate, and an episode that wanders until ``max_time`` (1.8 x the nominal time)
is the main risk to the budget. The measured cycle costs and episode wall times are in
``docs/measurements.md`` (``hinav report DIR --measurements``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from scipy import ndimage

from hinav._types import FloatArray
from hinav.bench.figures import Figure, paths_figure
from hinav.bench.store import Store
from hinav.bench.suite import SUITES, Suite, stack, trial_seed, world_rng
from hinav.bench.tables import Comparison, compare, fmt_rate, fmt_stat
from hinav.bench.tables import md_table as _table
from hinav.bench.tables import mean_of as _mean
from hinav.bench.tables import missing_note as _missing
from hinav.bench.worlds import (
    OBSTACLE_RADIUS,
    ROBOT_RADIUS,
    SAFETY_MARGIN,
    V_MAX,
    global_path_of,
)
from hinav.bench.worlds import ROUND as _ROUND
from hinav.bench.worlds import base_spec as _base_spec
from hinav.bench.worlds import rnd as _r
from hinav.bench.worlds import xy as _xy
from hinav.core.path import Path

NAME = "paper-planning"
PLANNING_METHODS = ("dwa+adaptive-mpc", "improved-dwa+adaptive-mpc")
"""Traditional and proposed DWA, both with the adaptive MPC (also scene I's methods)."""

# ============================================================================ the worlds


def _segment_distance(a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray) -> float:
    """Minimum distance [m] between segments ``a0-a1`` and ``b0-b1`` (each ``(2,)``)."""

    def cross(o: FloatArray, p: FloatArray, q: FloatArray) -> float:
        return float((p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]))

    d1, d2 = cross(b0, b1, a0), cross(b0, b1, a1)
    d3, d4 = cross(a0, a1, b0), cross(a0, a1, b1)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return 0.0

    def point_seg(p: FloatArray, s0: FloatArray, s1: FloatArray) -> float:
        d = s1 - s0
        t = float(np.clip(np.dot(p - s0, d) / max(float(np.dot(d, d)), 1e-24), 0.0, 1.0))
        return float(np.linalg.norm(p - (s0 + t * d)))

    return min(
        point_seg(a0, b0, b1), point_seg(a1, b0, b1), point_seg(b0, a0, a1), point_seg(b1, a0, a1)
    )


class CorridorGrid:
    """Free space of the robot's centre in a band around a path, on a path-aligned grid.

    Cells are laid out in path coordinates ``(s, d)`` (arc length, signed lateral offset)
    with ``0 <= s <= L`` and ``|d| <= half_width``, each mapped to the world point
    ``p(s) + d n(s)`` (``n`` the left normal). A cell is blocked when its world point is
    closer than ``clearance`` to an obstacle centre. :meth:`connected` tells whether the
    start cell ``(0, 0)`` and the goal cell ``(L, 0)`` are joined by 4-connected free cells.

    Because neighbouring cell centres are at most ``resolution * (1 + half_width * kappa)``
    apart in the world and every free centre is ``clearance`` from every obstacle centre,
    a connected chain is a polyline that keeps at least ``clearance - resolution`` from the
    obstacle centres: with ``clearance = r_obstacle + r_robot + margin + resolution`` the
    robot can drive it with the full safety margin. The mapping is one-to-one as long as
    ``half_width`` is below the smallest corner radius of the path.

    Args:
        path: The global path.
        half_width: Half width of the band [m].
        clearance: Blocking distance from an obstacle centre [m].
        resolution: Cell size [m].
    """

    def __init__(
        self, path: Path, *, half_width: float, clearance: float, resolution: float = 0.05
    ) -> None:
        n_s = max(math.ceil(path.length / resolution), 1) + 1
        s = np.linspace(0.0, path.length, n_s)
        n_d = 2 * round(half_width / resolution) + 1
        d = np.linspace(-half_width, half_width, n_d)
        heading = path.heading_at(s)
        normal = np.stack([-np.sin(heading), np.cos(heading)], axis=1)  # (S, 2)
        self.points: FloatArray = path.point_at(s)[:, None, :] + d[None, :, None] * normal[:, None]
        self.free = np.ones((n_s, n_d), dtype=bool)
        self.clearance = float(clearance)
        self._mid = n_d // 2

    def blocked_by(self, center: FloatArray) -> np.ndarray:
        """``(S, D)`` mask of the cells an obstacle at ``center`` ``(2,)`` [m] blocks."""
        diff = self.points - np.asarray(center, dtype=float)
        return np.asarray(np.einsum("ijk,ijk->ij", diff, diff) < self.clearance**2)

    def connected(self, extra: np.ndarray | None = None) -> bool:
        """Whether start and goal are connected (with the cells of ``extra`` also blocked)."""
        free = self.free if extra is None else self.free & ~extra
        if not (free[0, self._mid] and free[-1, self._mid]):
            return False
        labels, _ = ndimage.label(free)  # 4-connectivity
        return bool(labels[0, self._mid] == labels[-1, self._mid])

    def add(self, center: FloatArray) -> bool:
        """Block the cells of an obstacle at ``center`` if start and goal stay connected.

        Returns:
            Whether the obstacle was accepted.
        """
        mask = self.blocked_by(center)
        if not self.connected(mask):
            return False
        self.free &= ~mask
        return True


def corridor_exists(
    path: Path,
    centers: FloatArray,
    *,
    obstacle_radius: float = OBSTACLE_RADIUS,
    half_width: float = 1.5,
    resolution: float = 0.05,
) -> bool:
    """Whether a collision-free corridor with the full safety margin joins start and goal.

    See :class:`CorridorGrid`; the clearance is ``obstacle_radius + ROBOT_RADIUS +
    SAFETY_MARGIN + resolution`` [m].

    Args:
        path: The global path.
        centers: ``(K, 2)`` obstacle centres [m].
        obstacle_radius: Obstacle radius [m].
        half_width: Half width of the band around the path that the corridor must stay in [m].
        resolution: Grid cell size [m].
    """
    clearance = obstacle_radius + ROBOT_RADIUS + SAFETY_MARGIN + resolution
    grid = CorridorGrid(path, half_width=half_width, clearance=clearance, resolution=resolution)
    for c in np.asarray(centers, dtype=float).reshape(-1, 2):
        grid.free &= ~grid.blocked_by(c)
    return grid.connected()


@dataclass(frozen=True, kw_only=True)
class RandomRouteWorld:
    """Random obstacle fields along a random rectilinear warehouse route (paper §4.1).

    The generator, in the order of its random draws (every draw is made whatever the
    outcome of the checks, so the checks never shift the random stream of later draws
    within one attempt):

    1. **Route.** Draw the number of legs ``n`` uniformly in ``legs``, ``n - 1`` turns of
       +-90 degrees (left/right with equal probability), the corner radius ``r``
       uniformly in ``corner_radius`` and raw leg weights ``w_i ~ U(0.5, 1.5)``. Leg
       lengths are ``w_i / sum(w) * P`` with ``P = route_length + (n - 1)(2 - pi/2) r``,
       so that the route *after* rounding each corner with an arc of radius ``r`` is
       ``route_length`` long. The route starts at the origin heading +x. The attempt is
       rejected (and the next attempt drawn) when a leg is shorter than ``min_leg`` or
       two non-adjacent legs come closer than ``leg_separation`` (no crossing, no two
       aisles in one sensor's view).
    2. **Obstacles.** Groups are placed along the rounded path at arc lengths
       ``s_1 = clear_ends + U(0, spacing_max)``, ``s_{k+1} = s_k + U(spacing)``, up to
       ``L - clear_ends``. A group's first disc sits at the lateral offset
       ``d ~ U(-lateral, lateral)`` (on or near the path: with ``lateral = 0.5`` m, 90 %
       of groups block the robot's swept band of half width 0.45 m). With probability
       ``pair_prob`` a second disc is added at centre distance ``D ~ U(pair_distance)``
       from the first, towards the path's other side, at an angle ``U(-45, 45)`` degrees
       from the path normal: pairs with ``D < 0.9`` m cannot be passed between (the
       robot needs ``2 (0.2 + 0.15 + 0.1) = 0.9`` m between centres), the others leave a
       narrow gap.
    3. **Checks.** A disc is dropped when it lies within ``clear_radius`` of the start or
       the goal, overlaps an accepted disc, or would leave no collision-free corridor
       with the full safety margin inside the band ``|d| <= corridor_half_width`` around
       the path (:class:`CorridorGrid`, 5 cm cells). So every world is solvable in
       principle by a robot that keeps its safety margin without leaving the band.

    There are no walls: the robot may leave the band, but the world bounds (the route's
    bounding box plus ``bounds_margin``) are a collision. The parameters were fixed from
    the paper's description (obstacle, robot and margin radii; a ~100 m route with
    straights and turns) before any planner was run on these worlds.
    """

    name: str = "random-route"
    version: int = 1
    route_length: float = 100.0  # [m] length of the rounded global path
    legs: tuple[int, int] = (4, 6)  # inclusive range of the number of straight legs
    min_leg: float = 8.0  # [m]
    leg_separation: float = 6.0  # [m] between non-adjacent legs
    corner_radius: tuple[float, float] = (1.5, 2.0)  # [m]
    spacing: tuple[float, float] = (2.5, 6.0)  # [m] arc length between obstacle groups
    lateral: float = 0.5  # [m] max |lateral offset| of a group's first disc
    pair_prob: float = 0.35  # probability that a group has a second disc
    pair_distance: tuple[float, float] = (0.7, 1.6)  # [m] centre distance within a pair
    clear_ends: float = 3.0  # [m] arc length kept free at the start and the goal
    clear_radius: float = 2.0  # [m] Euclidean distance kept free around start and goal
    corridor_half_width: float = 1.5  # [m]
    bounds_margin: float = 4.0  # [m]
    max_time_factor: float = 1.8  # max_time = factor * route_length / v_max [s]

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def route(self, rng: np.random.Generator) -> tuple[FloatArray, float]:
        """Draw the route polyline ``(n + 1, 2)`` [m] and its corner radius [m]."""
        for _ in range(1000):
            n = int(rng.integers(self.legs[0], self.legs[1] + 1))
            turns = rng.choice(np.array([-1.0, 1.0]), size=n - 1)
            radius = float(rng.uniform(*self.corner_radius))
            weights = rng.uniform(0.5, 1.5, size=n)
            total = self.route_length + (n - 1) * (2.0 - math.pi / 2.0) * radius
            lengths = weights / weights.sum() * total
            if lengths.min() < self.min_leg:
                continue
            pts = [np.zeros(2)]
            heading = 0.0
            for i in range(n):
                pts.append(pts[-1] + lengths[i] * np.array([math.cos(heading), math.sin(heading)]))
                if i < n - 1:
                    heading += turns[i] * math.pi / 2.0
            poly: FloatArray = np.round(np.array(pts, dtype=float), _ROUND)
            ok = all(
                _segment_distance(poly[i], poly[i + 1], poly[j], poly[j + 1]) >= self.leg_separation
                for i in range(n)
                for j in range(i + 2, n)
            )
            if ok:
                return poly, round(radius, _ROUND)
        msg = "no route satisfies the constraints in 1000 attempts"
        raise RuntimeError(msg)  # pragma: no cover

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        rng = world_rng(seed, trial, self.name)
        poly, radius = self.route(rng)
        path = global_path_of(poly, radius)
        length = path.length
        clearance = OBSTACLE_RADIUS + ROBOT_RADIUS + SAFETY_MARGIN + 0.05
        grid = CorridorGrid(path, half_width=self.corridor_half_width, clearance=clearance)
        start, goal = path.start, path.end
        accepted: list[FloatArray] = []
        s = self.clear_ends + float(rng.uniform(0.0, self.spacing[1]))
        while s <= length - self.clear_ends:
            d = float(rng.uniform(-self.lateral, self.lateral))
            has_pair = bool(rng.uniform() < self.pair_prob)
            dist = float(rng.uniform(*self.pair_distance))
            beta = float(rng.uniform(-math.pi / 4.0, math.pi / 4.0))
            gap = float(rng.uniform(*self.spacing))
            heading = float(path.heading_at(s))
            tangent = np.array([math.cos(heading), math.sin(heading)])
            normal = np.array([-tangent[1], tangent[0]])
            first = path.point_at(s) + d * normal
            group = [first]
            if has_pair:
                side = -1.0 if d >= 0 else 1.0
                group.append(
                    first + dist * (side * math.cos(beta) * normal + math.sin(beta) * tangent)
                )
            for c in group:
                c = np.round(c, _ROUND)
                if min(np.linalg.norm(c - start), np.linalg.norm(c - goal)) < self.clear_radius:
                    continue
                if any(np.linalg.norm(c - a) < 2 * OBSTACLE_RADIUS + 0.05 for a in accepted):
                    continue
                if grid.add(c):
                    accepted.append(c)
            s += gap
        lo = poly.min(axis=0) - self.bounds_margin
        hi = poly.max(axis=0) + self.bounds_margin
        obstacles = [{"circle": {"center": _xy(c), "radius": OBSTACLE_RADIUS}} for c in accepted]
        return _base_spec(
            name=f"random-route-{trial}",
            description=f"Random warehouse route, trial {trial}, seed {seed}: "
            f"{len(poly) - 1} legs, {len(accepted)} obstacles.",
            path_points=[_xy(p) for p in poly],
            corner_radius=radius,
            bounds=(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])),
            obstacles=obstacles,
            max_time=_r(self.max_time_factor * self.route_length / V_MAX),
            seed=trial_seed(seed, trial),
        )


ROUTES = RandomRouteWorld()
"""The route worlds of ``paper-planning`` and ``paper-tracking``."""

# ============================================================================ the report


# The paper's numbers (Wang et al. 2025, Table 2).
PAPER_TABLE2 = {
    "dwa+adaptive-mpc": {"path_length_m": 111.9768, "success_pct": 60.0},
    "improved-dwa+adaptive-mpc": {"path_length_m": 103.3942, "success_pct": 95.0},
}
TABLE2_ROWS = (
    ("dwa+adaptive-mpc", "Traditional DWA"),
    ("improved-dwa+adaptive-mpc", "Proposed DWA"),
)


def table2(summary: dict[str, Any]) -> list[str]:
    """Table 2 in the paper's layout, our figures beside the paper's."""
    methods = summary["methods"]
    header = ["", *[f"{label} ({who})" for _, label in TABLE2_ROWS for who in ("ours", "paper")]]
    length_row, success_row = ["Average path length (m)"], ["Success rate (%)"]
    for key, _ in TABLE2_ROWS:
        m = methods.get(key)
        length_row += [
            fmt_stat(m["metrics_successful"].get("path_length_m")) if m else "–",
            f"{PAPER_TABLE2[key]['path_length_m']:.4f}",
        ]
        success_row += [
            fmt_rate(m["success_rate"]) if m else "–",
            f"{PAPER_TABLE2[key]['success_pct']:.0f}",
        ]
    lines = ["### Table 2 (paper §4.1): average path length and success rate", ""]
    lines += _table(header, [length_row, success_row])
    lines += [
        "",
        "Path length: mean over the successful trials ± 95 % CI; success rate with "
        "its 95 % Wilson interval. Methods: traditional = `dwa+adaptive-mpc`, proposed = "
        "`improved-dwa+adaptive-mpc`.",
    ]
    return lines


def comparisons(summary: dict[str, Any]) -> list[Comparison]:
    """The path length and success rate changes of Table 2, ours beside the paper's."""
    suite = NAME
    out: list[Comparison] = []
    std, imp = "dwa+adaptive-mpc", "improved-dwa+adaptive-mpc"
    a = _mean(summary, std, "path_length_m", attr="metrics_successful")
    b = _mean(summary, imp, "path_length_m", attr="metrics_successful")
    diff = None if a is None or b is None else b - a
    out.append(
        compare(
            suite,
            "mean path length change, proposed - traditional DWA",
            diff,
            -8.5826,
            "m",
            _missing(summary, (std, imp)),
        )
    )
    ra = summary.get("methods", {}).get(std, {}).get("success_rate", {}).get("value")
    rb = summary.get("methods", {}).get(imp, {}).get("success_rate", {}).get("value")
    dpp = None if ra is None or rb is None else 100.0 * (rb - ra)
    out.append(
        compare(
            suite,
            "success rate change, proposed - traditional DWA",
            dpp,
            35.0,
            "pp",
            _missing(summary, (std, imp)),
        )
    )
    return out


def fig12_planning(store: Store, out: FsPath) -> Figure:
    """Fig. 12: driven paths (and local paths) of the standard and the improved DWA."""
    return paths_figure(
        store,
        out,
        key="fig12_planning_paths",
        title="Fig. 12 analogue: standard vs improved DWA (+ adaptive MPC)",
        suite=NAME,
        methods=PLANNING_METHODS,
        local_paths=True,
    )


SUITES.register(NAME)(
    Suite(
        name=NAME,
        description="§4.1/Table 2: standard vs improved DWA (+ adaptive MPC), 20 random "
        "obstacle fields along a ~100 m route",
        default_trials=20,  # the paper's protocol: the largest share of `bench all`'s budget
        methods=(stack("dwa", "adaptive-mpc"), stack("improved-dwa", "adaptive-mpc")),
        generator=ROUTES,
        metrics=(
            "success",
            "path_length_m",
            "time_s",
            "min_clearance_m",
            "iae_x_global",
            "iae_y_global",
            "max_lateral_error_global",
        ),
        estimated_s=10.0,
        report=table2,
        comparisons=comparisons,
        figures=(fig12_planning,),
    )
)


__all__ = [
    "PAPER_TABLE2",
    "PLANNING_METHODS",
    "ROUTES",
    "CorridorGrid",
    "RandomRouteWorld",
    "comparisons",
    "corridor_exists",
    "fig12_planning",
    "table2",
]
