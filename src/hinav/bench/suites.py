"""Benchmark suites: seeded world generators and the methods compared on them (paper §4).

A :class:`Suite` names the methods it compares (a :class:`Method` is a planner, a
controller and their parameters), the number of trials it runs by default, the metrics it
is about, and a *seeded world generator*: ``suite.scenario(trial, seed)`` builds the same
world for the same ``(trial, seed)`` in any process, and every method of a trial is run on
that same world (common random numbers). Generators build a scenario *spec* (the dict a
scenario YAML holds) and validate it with :class:`~hinav.scenario.spec.ScenarioSpec`, so a
generated world obeys exactly the rules of a hand-written one; coordinates are rounded to
0.1 mm so that the spec is exactly reproducible from its JSON.

Randomness: the world of trial ``k`` under seed ``S`` is drawn from
``np.random.default_rng(SeedSequence(entropy=S, spawn_key=(k, stream)))`` where ``stream``
is a constant of the generator (CRC-32 of its name), and the episode seed (simulator and
stack randomness) is :func:`trial_seed` ``(S, k)``. Both depend on nothing else.

Suites (``SUITES``; ``hinav bench all`` runs the four ``paper-*``/``scene-*`` suites):

* ``paper-planning`` (§4.1, Table 2, Fig. 12): standard vs improved DWA, both with the
  proposed MPC, on 20 random obstacle fields along a ~100 m warehouse route.
* ``paper-tracking`` (§4.2, Table 3, Figs. 13–15): the improved DWA with PID, MPC
  (Np = 10) and the curvature-adaptive MPC on the same kind of worlds.
* ``scene-1`` (§4.3.1, Fig. 19): two obstacles with a passable gap, then a third.
* ``scene-2`` (§4.3.2, Figs. 21–22): a person walking back and forth along and across the
  path; ``dwa+pid`` against the full stack.
* ``smoke``: a 6 m straight with one obstacle beside it, for tests and a quick check.

Time budget of ``hinav bench all --jobs 2`` (about 5 min = 600 core-seconds on 2 cores):
a 100 m route at v_max = 0.3 m/s is 333 s simulated, about 3400 control cycles at 10 Hz
(more when the robot slows down to avoid obstacles: budget 4000); at the assumed 2.5 ms
per cycle for the full stack (DWA + MPC + simulator + lidar) one route episode costs about
10 s. ``paper-planning``: 20 trials x 2 methods x 10 s = 400 core-s (the paper's
protocol, fixed). ``paper-tracking``: 4 trials x 3 methods x 10 s = 120 core-s.
``scene-1``: 5 x 2 x (12 m -> ~450 cycles -> 1.1 s) = 11 core-s. ``scene-2``: 5 x 2 x
(16 m -> ~650 cycles -> 1.6 s) = 16 core-s. Total ~550 core-s, ~275 s wall on 2 workers,
plus ~10 s of process start-up and world generation. Episodes that end early (a collision,
the progress checker's ``stuck``) cost less; an episode that wanders until ``max_time``
(600 s on the routes) costs up to 1.8x a nominal one, which is the main risk to the budget.

Measured on the 2-core machine (``none`` + ``pid``, 25–30 discs placed off the path): a
route episode is 3350 cycles, 2.6–2.9 s wall, 0.8 ms per cycle of which 0.2 ms is the
controller and 0.6 ms the simulator, lidar and logging; so the planner and MPC may use
~1.7 ms per cycle on average for the budget above to hold.
"""

from __future__ import annotations

import hashlib
import json
import math
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from scipy import ndimage

from hinav import __version__ as HINAV_VERSION
from hinav._types import FloatArray
from hinav.config import validate
from hinav.core.path import Path, round_corners
from hinav.registry import Registry
from hinav.scenario.spec import Scenario, ScenarioSpec, build_scenario

if TYPE_CHECKING:
    from hinav.sim.episode import EpisodeResult

# ============================================================================ constants

OBSTACLE_RADIUS = 0.2  # [m] paper §4.1
ROBOT_RADIUS = 0.15  # [m] paper §4.1
SAFETY_MARGIN = 0.1  # [m] paper §4.1
PERSON_RADIUS = 0.25  # [m] a walking person seen from above (§4.3.2)
V_MAX = 0.3  # [m/s] Table 1
PATH_SPACING = 0.05  # [m] resampling of the global path (the scenario default)
_ROUND = 4  # decimals [m] of generated coordinates (0.1 mm)

ROBOT_SPEC: dict[str, Any] = {
    "model": "unicycle",
    "radius": ROBOT_RADIUS,
    "safety_margin": SAFETY_MARGIN,
    "max_speed": V_MAX,
    "max_yaw_rate": 1.0,  # [rad/s] Table 1
    "max_accel": 0.5,  # [m/s^2] (not given by the paper; as the built-in scenarios)
    "max_yaw_accel": 2.0,  # [rad/s^2] (idem)
}
SENSOR_SPEC: dict[str, Any] = {
    "lidar": {"range": 5.0, "beams": 360, "fov": 2.0 * math.pi, "noise_std": 0.0}
}


# ============================================================================ seeding


def trial_seed(seed: int, trial: int) -> int:
    """The episode seed of trial ``trial`` of a sweep with base seed ``seed``.

    ``SeedSequence(entropy=seed, spawn_key=(trial,))``'s first 32-bit word: independent
    streams per trial, the same in every process and on every machine.

    Args:
        seed: Base seed of the sweep, >= 0.
        trial: Trial index, >= 0.

    Returns:
        A seed in ``[0, 2**32)``.
    """
    ss = np.random.SeedSequence(entropy=int(seed), spawn_key=(int(trial),))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def world_rng(seed: int, trial: int, stream: str) -> np.random.Generator:
    """The generator that draws the world of ``trial`` under ``seed`` for generator ``stream``."""
    key = zlib.crc32(stream.encode("utf-8"))
    ss = np.random.SeedSequence(entropy=int(seed), spawn_key=(int(trial), key))
    return np.random.default_rng(ss)


def _r(x: float) -> float:
    return round(float(x), _ROUND)


def _xy(p: FloatArray) -> list[float]:
    return [_r(p[0]), _r(p[1])]


# ============================================================================ methods


@dataclass(frozen=True, kw_only=True)
class Method:
    """One navigation stack compared in a suite.

    Attributes:
        name: Label in tables and the store (``"improved-dwa+adaptive-mpc"``).
        planner: Registered planning layer name (``hinav list``).
        controller: Registered controller name.
        planner_params: Overrides of the planner's parameters (default: its own defaults).
        controller_params: Overrides of the controller's parameters.
        scenario: Top-level sections of the scenario spec that this method replaces in every
            trial's world (e.g. ``{"robot": {...}, "sensor": {...}}`` for a robot profile);
            empty: the generator's spec as it is.
    """

    name: str
    planner: str
    controller: str
    planner_params: Mapping[str, Any] = field(default_factory=dict)
    controller_params: Mapping[str, Any] = field(default_factory=dict)
    scenario: Mapping[str, Any] = field(default_factory=dict)

    def config(self) -> dict[str, Any]:
        """The JSON-ready configuration (what the config hash covers)."""
        out = {
            "planner": self.planner,
            "controller": self.controller,
            "planner_params": dict(self.planner_params),
            "controller_params": dict(self.controller_params),
        }
        if self.scenario:  # only when set, so the hashes of existing methods stay the same
            out["scenario"] = dict(self.scenario)
        return out


def stack(planner: str, controller: str, **kw: Any) -> Method:
    """A :class:`Method` named ``planner+controller``."""
    return Method(name=f"{planner}+{controller}", planner=planner, controller=controller, **kw)


# ============================================================================ generators


class WorldGenerator(Protocol):
    """Draws the scenario spec of one trial."""

    @property
    def name(self) -> str:
        """Generator name (also its random stream key)."""
        ...

    @property
    def version(self) -> int:
        """Bumped whenever the worlds it draws change (part of the config hash)."""
        ...

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        """The scenario spec dict of ``trial`` under ``seed`` (deterministic)."""
        ...

    def params(self) -> dict[str, Any]:
        """The generator's parameters (JSON-ready; part of the config hash)."""
        ...


def _base_spec(
    *,
    name: str,
    description: str,
    path_points: list[list[float]],
    corner_radius: float,
    bounds: tuple[float, float, float, float],
    obstacles: list[dict[str, Any]],
    max_time: float,
    seed: int,
) -> dict[str, Any]:
    start = path_points[0]
    second = path_points[1]
    yaw = math.atan2(second[1] - start[1], second[0] - start[0])
    return {
        "name": name,
        "description": description,
        "robot": dict(ROBOT_SPEC),
        "start": [start[0], start[1], _r(yaw)],
        "goal": list(path_points[-1]),
        "global_path": {
            "points": path_points,
            "corner_radius": _r(corner_radius),
            "spacing": PATH_SPACING,
        },
        "world": {"bounds": [_r(b) for b in bounds], "obstacles": obstacles},
        "sensor": SENSOR_SPEC,
        "sim": {"dt": 0.02, "control_period": 0.1, "max_time": max_time, "goal_tolerance": 0.2},
        "seed": int(seed),
    }


def global_path_of(points: FloatArray, corner_radius: float) -> Path:
    """The global path exactly as :func:`~hinav.scenario.spec.build_scenario` builds it."""
    pts = np.asarray(points, dtype=float)
    if corner_radius > 0:
        pts = round_corners(pts, corner_radius)
    return Path(pts).resample(PATH_SPACING)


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


@dataclass(frozen=True, kw_only=True)
class GapScene:
    """Scene I (§4.3.1): two obstacles with a passable gap, then a third one.

    A 12 m straight along +x from the origin. Obstacle A sits on the path, slightly to
    the left: ``(x_A, y_A)`` with ``x_A ~ 4 + U(-0.3, 0.3)``, ``y_A ~ U(0, 0.2)`` (so the
    robot must leave the path). Obstacle B is on the right at centre distance
    ``D ~ U(1.1, 1.3)`` m from A, shifted forward by ``U(0, 0.4)`` m: the gap between the
    discs is ``D - 0.4 = 0.7..0.9`` m, more than the robot's 0.3 m diameter plus two 0.1 m
    margins. Passing through the gap keeps the robot within ~0.5 m of the path; going
    round both discs on the right takes it to ~1.5 m, round A on the left to ~0.6 m.
    Obstacle C is further on, ``x_C = x_A + U(3.5, 4.5)``, ``y_C ~ U(-0.15, 0.15)``
    ("bypassing the last obstacle"). Every draw is made in this order.
    """

    name: str = "gap-scene"
    version: int = 1
    length: float = 12.0  # [m]

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def obstacles(self, trial: int, seed: int) -> FloatArray:
        """``(3, 2)`` centres [m] of A, B and C."""
        rng = world_rng(seed, trial, self.name)
        xa = 4.0 + float(rng.uniform(-0.3, 0.3))
        ya = float(rng.uniform(0.0, 0.2))
        dist = float(rng.uniform(1.1, 1.3))
        dx = float(rng.uniform(0.0, 0.4))
        xb = xa + dx
        yb = ya - math.sqrt(dist**2 - dx**2)
        xc = xa + float(rng.uniform(3.5, 4.5))
        yc = float(rng.uniform(-0.15, 0.15))
        return np.round(np.array([[xa, ya], [xb, yb], [xc, yc]]), _ROUND)

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        centers = self.obstacles(trial, seed)
        return _base_spec(
            name=f"scene-1-{trial}",
            description="Scene I: two obstacles with a passable gap, then a third.",
            path_points=[[0.0, 0.0], [self.length, 0.0]],
            corner_radius=0.0,
            bounds=(-1.0, -3.0, self.length + 1.0, 3.0),
            obstacles=[{"circle": {"center": _xy(c), "radius": OBSTACLE_RADIUS}} for c in centers],
            max_time=120.0,
            seed=trial_seed(seed, trial),
        )


@dataclass(frozen=True, kw_only=True)
class PersonScene:
    """Scene II (§4.3.2): a person walking back and forth along and across the path.

    A 16 m straight along +x from the origin, no static obstacles. The person is a disc
    of radius 0.25 m walking ``pingpong`` over three waypoints that zig-zag across the
    path: ``(x0, y1), (x0 + 3, -y2), (x0 + 6, y3)`` with ``x0 ~ 5 + U(-0.5, 0.5)`` and
    ``y1, y2, y3 ~ U(0.6, 1.0)``, at ``U(0.25, 0.4)`` m/s, starting after ``U(0, 5)`` s; so
    the robot meets it walking towards it and walking its way, and crossing the path.
    Draws are made in this order.
    """

    name: str = "person-scene"
    version: int = 1
    length: float = 16.0  # [m]

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        rng = world_rng(seed, trial, self.name)
        x0 = 5.0 + float(rng.uniform(-0.5, 0.5))
        ys = rng.uniform(0.6, 1.0, size=3)
        speed = float(rng.uniform(0.25, 0.4))
        t0 = float(rng.uniform(0.0, 5.0))
        waypoints = [[_r(x0), _r(ys[0])], [_r(x0 + 3.0), _r(-ys[1])], [_r(x0 + 6.0), _r(ys[2])]]
        person = {
            "moving": {
                "name": "person",
                "circle": {"radius": PERSON_RADIUS},
                "waypoints": waypoints,
                "speed": _r(speed),
                "mode": "pingpong",
                "start_time": _r(t0),
            }
        }
        return _base_spec(
            name=f"scene-2-{trial}",
            description="Scene II: a person walking back and forth across the path.",
            path_points=[[0.0, 0.0], [self.length, 0.0]],
            corner_radius=0.0,
            bounds=(-1.0, -3.0, self.length + 1.0, 3.0),
            obstacles=[person],
            max_time=150.0,
            seed=trial_seed(seed, trial),
        )


@dataclass(frozen=True, kw_only=True)
class SmokeWorld:
    """A 6 m straight with one disc beside it: ``x ~ 3 + U(-0.5, 0.5)``, ``|y| ~ U(0.6, 0.8)``
    on a random side (so even the no-planning stack passes it)."""

    name: str = "smoke"
    version: int = 1

    def params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        rng = world_rng(seed, trial, self.name)
        x = 3.0 + float(rng.uniform(-0.5, 0.5))
        y = float(rng.uniform(0.6, 0.8)) * float(rng.choice(np.array([-1.0, 1.0])))
        return _base_spec(
            name=f"smoke-{trial}",
            description="Smoke test: a 6 m straight with one obstacle beside it.",
            path_points=[[0.0, 0.0], [6.0, 0.0]],
            corner_radius=0.0,
            bounds=(-1.0, -2.0, 7.0, 2.0),
            obstacles=[{"circle": {"center": [_r(x), _r(y)], "radius": OBSTACLE_RADIUS}}],
            max_time=60.0,
            seed=trial_seed(seed, trial),
        )


# ============================================================================ suites

ExtraMetrics = Callable[[Scenario, "EpisodeResult"], dict[str, Any]]


@dataclass(frozen=True, kw_only=True)
class Suite:
    """A benchmark: methods x trials on seeded worlds.

    Attributes:
        name: Registry name (``hinav bench NAME``).
        description: One line for ``hinav list``.
        default_trials: Trials run when ``--trials`` is not given.
        methods: The compared methods (unique names).
        generator: The seeded world generator.
        metrics: Metric keys of interest (report tables, the CLI summary).
        extra_metrics: Suite-specific metrics computed from the scenario and the episode
            (deterministic; stored with the episode's metrics), or ``None``.
        estimated_s: Projected wall time of one trial with the full stack [s] (longest
            trials are scheduled first; see the module docstring for the arithmetic).
        select: Builds the suite restricted to a selection (``hinav bench NAME[SEL]``, e.g.
            ``barn[0:300:6]``), or ``None`` when the suite takes none.
        report: Extra report.md lines from the suite's ``summary.json`` entry, or ``None``.
    """

    name: str
    description: str
    default_trials: int
    methods: tuple[Method, ...]
    generator: WorldGenerator
    metrics: tuple[str, ...] = ("success", "path_length_m")
    extra_metrics: ExtraMetrics | None = None
    estimated_s: float = 1.0
    select: Callable[[Suite, str], Suite] | None = None
    report: Callable[[dict[str, Any]], list[str]] | None = None

    def __post_init__(self) -> None:
        names = [m.name for m in self.methods]
        if len(set(names)) != len(names):
            raise ValueError(f"suite {self.name!r}: duplicate method names {names}")
        if self.default_trials < 1:
            raise ValueError(f"suite {self.name!r}: default_trials must be >= 1")

    def method(self, name: str) -> Method:
        """The method called ``name``."""
        for m in self.methods:
            if m.name == name:
                return m
        raise KeyError(name)

    def spec(self, trial: int, seed: int, method: Method | None = None) -> dict[str, Any]:
        """The scenario spec dict of ``trial`` under ``seed`` (with ``method.scenario``'s
        sections in place of the generator's)."""
        spec = self.generator.spec(int(trial), int(seed))
        if method is not None and method.scenario:
            spec = {**spec, **method.scenario}
        return spec

    def scenario(self, trial: int, seed: int, method: Method | None = None) -> Scenario:
        """The validated, built scenario of ``trial`` under ``seed`` (the same world for
        every method; a method with ``scenario`` sections changes only those)."""
        spec = validate(
            ScenarioSpec, self.spec(trial, seed, method), source=f"{self.name}[{trial}]"
        )
        return build_scenario(spec)

    def config_hash(self, method: Method) -> str:
        """Hash of the method's config, the generator (name, version, parameters) and hinav's
        version: a stored trial with another hash is stale and is run again on resume."""
        payload = {
            "method": method.config(),
            "generator": {
                "name": self.generator.name,
                "version": self.generator.version,
                "params": self.generator.params(),
            },
            "hinav": HINAV_VERSION,
        }
        blob = json.dumps(payload, sort_keys=True, default=str).encode("utf-8")
        return hashlib.sha256(blob).hexdigest()[:16]


def through_gap(scenario: Scenario, result: EpisodeResult) -> dict[str, Any]:
    """Scene I metric ``through_gap``: 1.0 when the driven path crosses the segment joining
    the centres of the first two obstacles (it passed between them), else 0.0."""
    a = np.asarray(scenario.world.circles[0].center, dtype=float)
    b = np.asarray(scenario.world.circles[1].center, dtype=float)
    xs = np.append(result.log["x"], result.final_pose[0])
    ys = np.append(result.log["y"], result.final_pose[1])
    p0 = np.column_stack([xs[:-1], ys[:-1]])
    p1 = np.column_stack([xs[1:], ys[1:]])

    def cross(o: FloatArray, p: FloatArray, q: FloatArray) -> FloatArray:
        return np.asarray(
            (p[..., 0] - o[..., 0]) * (q[..., 1] - o[..., 1])
            - (p[..., 1] - o[..., 1]) * (q[..., 0] - o[..., 0])
        )

    # Segments p0-p1 and a-b intersect when each one's ends lie on both sides of the other.
    straddle_ab = cross(a, b, p0) * cross(a, b, p1) <= 0.0
    straddle_p = cross(p0, p1, a) * cross(p0, p1, b) <= 0.0
    moving = np.any(p1 != p0, axis=1)
    crossed = bool(np.any(straddle_ab & straddle_p & moving))
    return {"through_gap": 1.0 if crossed else 0.0}


SUITES: Registry[Suite] = Registry("suite")
PAPER_SUITES = ("paper-planning", "paper-tracking", "scene-1", "scene-2")
"""The suites ``hinav bench all`` runs."""

_ROUTES = RandomRouteWorld()

SUITES.register("paper-planning")(
    Suite(
        name="paper-planning",
        description="§4.1/Table 2: standard vs improved DWA (+ adaptive MPC), 20 random "
        "obstacle fields along a ~100 m route",
        default_trials=20,  # the paper's protocol; 40 episodes ~ 400 core-s (module doc)
        methods=(stack("dwa", "adaptive-mpc"), stack("improved-dwa", "adaptive-mpc")),
        generator=_ROUTES,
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
    )
)
SUITES.register("paper-tracking")(
    Suite(
        name="paper-tracking",
        description="§4.2/Table 3: improved DWA with PID, MPC (Np=10) and adaptive MPC on "
        "the same worlds",
        # The paper shows one run. 4 trials x 3 methods ~ 120 core-s keeps `bench all`
        # within ~5 min (module doc) and still gives a t-interval (t_0.975,3 = 3.18); with
        # the same seed these are the worlds of paper-planning's first 4 trials.
        default_trials=4,
        methods=(
            stack("improved-dwa", "pid"),
            stack("improved-dwa", "mpc"),
            stack("improved-dwa", "adaptive-mpc"),
        ),
        generator=_ROUTES,
        metrics=(
            "success",
            "iae_x",
            "iae_y",
            "iae_x_global",
            "iae_y_global",
            "np_mean",
            "path_length_m",
        ),
        estimated_s=10.0,
    )
)
SUITES.register("scene-1")(
    Suite(
        name="scene-1",
        description="§4.3.1/Fig. 19: pass between two obstacles, then bypass a third",
        default_trials=5,
        methods=(stack("dwa", "adaptive-mpc"), stack("improved-dwa", "adaptive-mpc")),
        generator=GapScene(),
        metrics=(
            "success",
            "through_gap",
            "path_length_m",
            "mean_error_y_global",
            "max_lateral_error_global",
            "min_clearance_m",
        ),
        extra_metrics=through_gap,
        estimated_s=1.1,
    )
)
SUITES.register("scene-2")(
    Suite(
        name="scene-2",
        description="§4.3.2/Fig. 22: a person walking back and forth across the path",
        default_trials=5,
        methods=(stack("dwa", "pid"), stack("improved-dwa", "adaptive-mpc")),
        generator=PersonScene(),
        metrics=(
            "success",
            "mean_error_x",
            "mean_error_y",
            "mean_error_x_global",
            "mean_error_y_global",
            "min_clearance_m",
        ),
        estimated_s=1.6,
    )
)
SUITES.register("smoke")(
    Suite(
        name="smoke",
        description="Quick check: a 6 m straight with one obstacle beside it (a few seconds)",
        default_trials=3,
        methods=(
            stack("none", "pid"),
            Method(
                name="none+pid-slow",
                planner="none",
                controller="pid",
                planner_params={"speed": 0.2},
            ),
        ),
        generator=SmokeWorld(),
        metrics=("success", "path_length_m", "time_s", "iae_x", "iae_y", "min_clearance_m"),
        estimated_s=0.3,
    )
)


def resolve_suites(name: str) -> list[Suite]:
    """The suites ``name`` stands for: ``all`` (:data:`PAPER_SUITES`), one registered name,
    or ``NAME[SELECTION]`` for a suite that takes a selection (:attr:`Suite.select`).

    Raises:
        InputError: An unknown name (the message lists the known ones), a selection for a
            suite that takes none, or a selection the suite refuses.
    """
    from hinav.errors import InputError

    if name == "all":
        return [SUITES.get(n) for n in PAPER_SUITES]
    base, selection = name, None
    if name.endswith("]") and "[" in name:
        base, selection = name[:-1].split("[", 1)
    if base not in SUITES:
        others = [n for n in SUITES.names() if n not in PAPER_SUITES]
        known = ", ".join(["all", *PAPER_SUITES, *others])
        raise InputError(f"unknown suite {base!r} (known: {known})", field="SUITE")
    suite = SUITES.get(base)
    if selection is None:
        return [suite]
    if suite.select is None:
        raise InputError(f"suite {base!r} takes no selection [...]", field="SUITE")
    return [suite.select(suite, selection)]


def suite_table() -> list[tuple[str, str]]:
    """``(name, description)`` of every suite, plus ``all``, for ``hinav list``."""
    rows = [(n, SUITES.get(n).description) for n in SUITES.names()]
    rows.append(("all", "the four paper suites: " + ", ".join(PAPER_SUITES)))
    return rows


__all__ = [
    "PAPER_SUITES",
    "SUITES",
    "CorridorGrid",
    "GapScene",
    "Method",
    "PersonScene",
    "RandomRouteWorld",
    "SmokeWorld",
    "Suite",
    "WorldGenerator",
    "corridor_exists",
    "global_path_of",
    "resolve_suites",
    "stack",
    "suite_table",
    "through_gap",
    "trial_seed",
    "world_rng",
]


# The public-benchmark suites (BARN, MRPB) register themselves on import.
from hinav.bench import public as _public  # noqa: E402, F401
