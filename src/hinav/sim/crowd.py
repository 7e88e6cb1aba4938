"""Pedestrians that walk like people: the social force model in the simulator.

Each person ``i`` is a disc (centre ``x_i`` [m], radius ``r_i`` [m]) with a velocity
``v_i`` [m/s] that walks to its current goal. Its acceleration [m/s^2] is the sum of a
driving term and exponential repulsions (forces per unit mass; Helbing and Molnar 1995,
Phys. Rev. E 51, 4282, Sec. II, in the circular form of Helbing, Farkas and Vicsek 2000,
Nature 407, 487, without their body-contact terms):

* driving: ``(v0_i e_i - v_i) / tau``, ``e_i`` the unit vector to the goal, ``v0_i`` the
  desired speed, ``tau`` the relaxation time;
* other people: ``sum_j A exp((r_i + r_j - d_ij) / B) n_ij w(phi_ij)``, ``d_ij`` the
  distance between the centres, ``n_ij`` the unit vector from ``j`` to ``i``;
* static obstacles: ``sum_W A_W exp((r_i - d_iW) / B_W) n_iW``, ``d_iW`` the distance to
  the nearest point of obstacle ``W`` (each static disc, each polygon, and the occupancy
  grid as one obstacle) and ``n_iW`` the unit vector from that point to ``i``;
* the robot, for *reactive* people only (an *oblivious* one does not see it):
  ``A_R exp((r_i + R - d_iR) / B_R) n_iR w(phi_iR)``, the robot a disc of its footprint's
  circumscribed radius ``R``.

The anisotropy ``w(phi) = lambda + (1 - lambda) (1 + cos(phi)) / 2`` weighs what is ahead
of a person (``phi`` = 0, weight 1) more than what is behind (``phi`` = pi, weight
``lambda``); ``phi`` is the angle between ``e_i`` and the direction to the other body
(Helbing, Farkas, Molnar and Vicsek 2002; Johansson, Helbing and Shukla 2007). The
circular specification needs no velocities of the others, so the robot enters by its
position only.

The state is integrated at the simulator's physics step ``dt`` by semi-implicit Euler
(``v += a dt``, the speed capped at ``max_speed_factor * v0``, then ``x += v dt``), vectorised
over people, and is a function of the scenario, the robot's poses and the seed only: the
same inputs give the same trajectories bit for bit.

A person walks to ``goals[k]``; within ``goal_radius`` of it the next goal becomes the
target (``loop``: on to the first after the last; ``pingpong``: back in reverse; ``once``:
the last goal is kept and the person stands there). Before ``start_time`` the person
stands still (an obstacle all the same). People do not see the time-parametrised moving
obstacles (``world.obstacles[].moving``) nor the obstacles a fault injects.

For the lidar, a person with ``body: legs`` is two discs of ``leg_radius``, ``leg_offset``
either side of the walking line, swinging ahead and behind by up to ``stride`` (scaled by
the speed over ``v0``) with the phase of the distance walked, one swing per
``step_length``; collisions always use the body disc.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hinav._types import BoolArray, FloatArray, IntArray
from hinav.core.distance import DistanceField
from hinav.core.geometry import closest_point_on_segments, points_in_polygons
from hinav.core.world import Snapshot
from hinav.scenario.world import CrowdConfig, PersonSpec

CROWD_STREAM = 0x63726F77
"""Spawn key of the crowd's random stream (the desired-speed noise) under the episode's
seed: independent of the simulator's and the faults' draws."""

_MODES = {"once": 0, "loop": 1, "pingpong": 2}
_TINY = 1e-12  # [m] distances below this have no direction
_MAX_EXPONENT = 30.0  # [-] a deep overlap pushes hard but finitely (exp(30) ~ 1e13)


def anisotropy(cos_phi: FloatArray, weight_behind: float) -> FloatArray:
    """``lambda + (1 - lambda) (1 + cos(phi)) / 2``: 1 ahead, ``lambda`` behind [-].

    Args:
        cos_phi: ``(...)`` cosine of the angle between the walking direction and the
            direction to the other body [-].
        weight_behind: ``lambda``, between 0 and 1 [-].
    """
    return np.asarray(weight_behind + (1.0 - weight_behind) * 0.5 * (1.0 + cos_phi))


def driving_force(
    velocities: FloatArray, desired_velocities: FloatArray, relaxation_time: float
) -> FloatArray:
    """``(v0 e - v) / tau`` ``(N, 2)`` [m/s^2].

    Args:
        velocities: ``(N, 2)`` [m/s].
        desired_velocities: ``(N, 2)`` ``v0 e`` [m/s].
        relaxation_time: ``tau`` [s].
    """
    return np.asarray((desired_velocities - velocities) / relaxation_time)


def pair_repulsion(
    positions: FloatArray,
    radii: FloatArray,
    directions: FloatArray,
    others: FloatArray,
    other_radii: FloatArray,
    strength: FloatArray | float,
    range_: FloatArray | float,
    weight_behind: float,
    exclude_self: bool = False,
) -> FloatArray:
    """Anisotropic exponential repulsion ``(N, M, 2)`` [m/s^2] of each disc of ``others``
    on each person: ``A exp((r_i + r_j - d_ij) / B) n_ij w(phi_ij)``.

    Args:
        positions: ``(N, 2)`` people's centres [m].
        radii: ``(N,)`` their radii [m].
        directions: ``(N, 2)`` unit walking directions ``e_i`` (zero: no preference) [-].
        others: ``(M, 2)`` centres of the repelling discs [m].
        other_radii: ``(M,)`` their radii [m].
        strength: ``A`` [m/s^2], one or ``(M,)``, one per disc.
        range_: ``B`` [m], one or ``(M,)``.
        weight_behind: ``lambda`` [-].
        exclude_self: The first ``N`` of ``others`` are the people themselves: no force of
            a person on itself.
    """
    dx = positions[:, 0, None] - others[None, :, 0]  # (N, M), from j to i
    dy = positions[:, 1, None] - others[None, :, 1]
    dist = np.hypot(dx, dy)
    if exclude_self:
        n = len(positions)
        dist[np.arange(n), np.arange(n)] = np.inf
    inv = np.divide(1.0, dist, out=np.zeros_like(dist), where=dist > _TINY)
    nx, ny = dx * inv, dy * inv
    cos_phi = -(nx * directions[:, 0, None] + ny * directions[:, 1, None])
    overlap = (radii[:, None] + other_radii[None, :] - dist) / range_
    magnitude = strength * np.exp(np.minimum(overlap, _MAX_EXPONENT))
    magnitude *= anisotropy(cos_phi, weight_behind)
    return np.stack([magnitude * nx, magnitude * ny], axis=-1)


def disc_repulsion(
    positions: FloatArray,
    radii: FloatArray,
    directions: FloatArray,
    others: FloatArray,
    other_radii: FloatArray,
    strength: float,
    range_: float,
    weight_behind: float,
    exclude_self: bool = False,
) -> FloatArray:
    """The sum ``(N, 2)`` [m/s^2] over ``others`` of :func:`pair_repulsion` (same
    arguments): ``sum_j A exp((r_i + r_j - d_ij) / B) n_ij w(phi_ij)``."""
    pairs = pair_repulsion(
        positions, radii, directions, others, other_radii, strength, range_, weight_behind,
        exclude_self,
    )  # fmt: skip
    return np.asarray(pairs.sum(axis=1))


class Walls:
    """The nearest points of a world's static geometry, for the obstacle repulsion.

    Every static disc and every polygon is one obstacle, and the occupancy grid (if any)
    one more, its distance read from a :class:`~hinav.core.distance.DistanceField`.

    Args:
        static: The world's static snapshot (discs, polygons, grid).
    """

    def __init__(self, static: Snapshot) -> None:
        self.centers = np.asarray(static.circle_centers, dtype=float)
        self.radii = np.asarray(static.circle_radii, dtype=float)
        self.polygons = static.polygons
        self.starts, self.ends = static.edges
        self.owner: IntArray = static.edge_owner
        self.offsets = np.zeros(len(self.polygons), dtype=np.intp)
        if self.polygons:
            self.offsets[1:] = np.cumsum([len(p) for p in self.polygons[:-1]])
        self.field = DistanceField(static.grid) if static.grid is not None else None
        if self.field is not None and not self.field.has_obstacles:
            self.field = None

    @property
    def count(self) -> int:
        """How many obstacles repel (columns of :meth:`nearest`)."""
        return len(self.radii) + len(self.polygons) + (self.field is not None)

    def nearest(self, points: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Distance to each obstacle and the unit vector from its nearest point.

        Args:
            points: ``(N, 2)`` [m].

        Returns:
            ``(N, K)`` distances [m] (negative inside a polygon) and ``(N, K, 2)`` unit
            vectors pointing out of the obstacle towards the point (zero where undefined).
        """
        p = np.asarray(points, dtype=float)
        dists: list[FloatArray] = []
        normals: list[FloatArray] = []
        if len(self.radii):
            diff = p[:, None, :] - self.centers[None, :, :]
            d = np.hypot(diff[..., 0], diff[..., 1])
            dists.append(d - self.radii[None, :])
            normals.append(_unit(diff, d))
        if self.polygons:
            closest = closest_point_on_segments(p[:, None, :], self.starts, self.ends)
            diff = p[:, None, :] - closest  # (N, E, 2)
            d = np.hypot(diff[..., 0], diff[..., 1])
            per_polygon = np.minimum.reduceat(d, self.offsets, axis=1)  # (N, P)
            # the nearest edges of each polygon (several at a vertex or on a medial axis)
            # share the pull: their unit vectors averaged
            nearest = d == per_polygon[:, self.owner]
            summed = np.add.reduceat(nearest[..., None] * _unit(diff, d), self.offsets, axis=1)
            n = _unit(summed, np.hypot(summed[..., 0], summed[..., 1]))
            inside = points_in_polygons(p, self.polygons, (self.starts, self.ends))
            dists.append(np.where(inside, -per_polygon, per_polygon))
            normals.append(np.where(inside[..., None], -n, n))
        if self.field is not None:
            d = self.field.query(p)
            grad = self.field.gradient(p)
            dists.append(d[:, None])
            normals.append(_unit(grad, np.hypot(grad[:, 0], grad[:, 1]))[:, None, :])
        if not dists:
            return np.zeros((len(p), 0)), np.zeros((len(p), 0, 2))
        return np.concatenate(dists, axis=1), np.concatenate(normals, axis=1)


def _unit(vectors: FloatArray, norms: FloatArray) -> FloatArray:
    """``vectors / norms`` ``(..., 2)``, zero where the norm is (nearly) zero."""
    inv = np.divide(1.0, norms, out=np.zeros(np.shape(norms)), where=norms > _TINY)
    return np.asarray(vectors * inv[..., None])


def wall_repulsion(
    positions: FloatArray, radii: FloatArray, walls: Walls, strength: float, range_: float
) -> FloatArray:
    """``sum_W A_W exp((r_i - d_iW) / B_W) n_iW`` ``(N, 2)`` [m/s^2] (isotropic).

    Args:
        positions: ``(N, 2)`` people's centres [m].
        radii: ``(N,)`` their radii [m].
        walls: The static obstacles.
        strength: ``A_W`` [m/s^2].
        range_: ``B_W`` [m].
    """
    dist, normal = walls.nearest(positions)
    magnitude = strength * np.exp(np.minimum((radii[:, None] - dist) / range_, _MAX_EXPONENT))
    return np.asarray(np.einsum("nk,nkd->nd", magnitude, normal))


@dataclass(frozen=True)
class Forces:
    """The terms of the social force on each person, ``(N, 2)`` [m/s^2] each."""

    driving: FloatArray
    people: FloatArray
    walls: FloatArray
    robot: FloatArray

    @property
    def total(self) -> FloatArray:
        return np.asarray(self.driving + self.people + self.walls + self.robot)


class Crowd:
    """The people of a scenario, walking with the social force model.

    Args:
        people: The persons (``world.people``), N >= 1.
        config: The model's parameters (``world.crowd``).
        static: The world's static snapshot: the walls the people keep away from.

    Attributes:
        names: ``(N,)`` labels.
        radii: ``(N,)`` body radii [m].
        legs: ``(N,)`` whether the lidar sees two legs rather than the body.
        reactive: ``(N,)`` whether the person keeps away from the robot.
        positions: ``(N, 2)`` centres [m] now.
        velocities: ``(N, 2)`` [m/s] now.
        headings: ``(N,)`` walking directions [rad] (the last one while standing).
        targets: ``(N,)`` index of each person's current goal.
    """

    def __init__(self, people: Sequence[PersonSpec], config: CrowdConfig, static: Snapshot) -> None:
        if not people:
            raise ValueError("a crowd needs at least one person")
        self.config = config
        self.specs = tuple(people)
        n = len(people)
        self.names = [p.name or f"person{i}" for i, p in enumerate(people)]
        self.radii = np.array([p.radius for p in people], dtype=float)
        self.speeds = np.array([p.speed for p in people], dtype=float)
        self.start_times = np.array([p.start_time for p in people], dtype=float)
        self.reactive: BoolArray = np.array([p.reactive for p in people], dtype=bool)
        self.legs: BoolArray = np.array([p.body == "legs" for p in people], dtype=bool)
        self.modes = np.array([_MODES[p.mode] for p in people], dtype=np.int64)
        self.goal_counts = np.array([len(p.goals) for p in people], dtype=np.int64)
        self.goals = np.zeros((n, int(self.goal_counts.max()), 2))
        for i, p in enumerate(people):
            self.goals[i, : len(p.goals)] = np.asarray(p.goals, dtype=float)
        self.starts = np.array(
            [p.start if p.start is not None else p.goals[0] for p in people], dtype=float
        )
        given = np.array([p.start is not None for p in people], dtype=bool)
        # without a start the person stands on the first goal and walks to the second
        self._first_target = np.where(given | (self.goal_counts == 1), 0, 1)
        self.walls = Walls(static)
        self._strengths = np.append(np.full(n, config.person_strength), config.robot_strength)
        self._ranges = np.append(np.full(n, config.person_range), config.robot_range)
        self.reset(0)

    def __len__(self) -> int:
        return len(self.radii)

    def reset(self, seed: int) -> None:
        """Everyone at the start, at rest, walking to the first goal.

        Args:
            seed: The episode's seed (draws the desired speeds when ``speed_noise > 0``).
        """
        n = len(self)
        self.positions = self.starts.copy()
        self.velocities = np.zeros((n, 2))
        self.targets = self._first_target.copy()
        self.step_sign = np.ones(n, dtype=np.int64)  # pingpong: +1 forward, -1 back
        self.arrived = np.zeros(n, dtype=bool)  # at the final goal (once, or one goal)
        self.walked = np.zeros(n)  # [m] distance walked: the gait's phase
        to_goal = self.goals[np.arange(n), self.targets] - self.positions
        self.headings = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        self.desired_speeds = self.speeds.copy()
        noise = self.config.speed_noise
        if noise > 0:
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(CROWD_STREAM,)))
            factor = 1.0 + noise * rng.standard_normal(n)
            self.desired_speeds = self.speeds * np.clip(factor, 0.5, 1.5)
        self._update_targets()

    # ------------------------------------------------------------------ the model
    def desired_velocities(self) -> FloatArray:
        """``v0_i e_i`` ``(N, 2)`` [m/s]; slowing within the goal radius of a final goal."""
        n = len(self)
        to_goal = self.goals[np.arange(n), self.targets] - self.positions
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        e = _unit(to_goal, dist)
        speed = np.where(
            self.arrived,
            self.desired_speeds * np.minimum(1.0, dist / self.config.goal_radius),
            self.desired_speeds,
        )
        return np.asarray(speed[:, None] * e)

    def forces(self, robot_position: FloatArray, robot_radius: float) -> Forces:
        """The social force's terms on everyone now.

        Args:
            robot_position: ``(2,)`` the robot's centre [m].
            robot_radius: Radius [m] of the disc that covers its footprint.
        """
        cfg = self.config
        desired = self.desired_velocities()
        speed = np.hypot(desired[:, 0], desired[:, 1])
        e = _unit(desired, speed)
        n = len(self)
        # the people and the robot in one pass: the robot is the last "other" disc
        others = np.vstack([self.positions, np.asarray(robot_position, dtype=float)[None, :2]])
        pairs = pair_repulsion(
            self.positions, self.radii, e, others, np.append(self.radii, robot_radius),
            self._strengths, self._ranges, cfg.anisotropy, exclude_self=True,
        )  # fmt: skip
        people = pairs[:, :n].sum(axis=1)
        robot = pairs[:, n] * self.reactive[:, None]
        return Forces(
            driving=driving_force(self.velocities, desired, cfg.relaxation_time),
            people=people,
            walls=wall_repulsion(
                self.positions, self.radii, self.walls, cfg.wall_strength, cfg.wall_range
            ),
            robot=robot,
        )

    def step(self, time: float, dt: float, robot_pose: FloatArray, robot_radius: float) -> None:
        """Advance everyone by ``dt`` (semi-implicit Euler).

        Args:
            time: Time at the start of the step [s] (who has started to walk).
            dt: Step [s].
            robot_pose: ``(3,)`` the robot's pose (x [m], y [m], yaw [rad]).
            robot_radius: Radius [m] of the disc that covers its footprint.
        """
        walking = time >= self.start_times - 1e-9
        accel = self.forces(np.asarray(robot_pose, dtype=float)[:2], robot_radius).total
        v = self.velocities + accel * dt
        speed = np.hypot(v[:, 0], v[:, 1])
        cap = self.config.max_speed_factor * self.desired_speeds
        v *= np.where(speed > cap, cap / np.maximum(speed, _TINY), 1.0)[:, None]
        v[~walking] = 0.0
        self.velocities = v
        self.positions = self.positions + v * dt
        speed = np.minimum(speed, cap) * walking
        self.walked += speed * dt
        moving = speed > 1e-3
        self.headings = np.where(moving, np.arctan2(v[:, 1], v[:, 0]), self.headings)
        self._update_targets()

    def _update_targets(self) -> None:
        """Switch to the next goal where the current one is reached."""
        n = len(self)
        to_goal = self.goals[np.arange(n), self.targets] - self.positions
        reached = np.hypot(to_goal[:, 0], to_goal[:, 1]) <= self.config.goal_radius
        reached &= ~self.arrived
        if not np.any(reached):
            return
        count, k = self.goal_counts, self.targets
        last = k == count - 1
        final = (count == 1) | ((self.modes == _MODES["once"]) & last)
        self.arrived |= reached & final
        step = reached & ~final
        loop = step & (self.modes == _MODES["loop"])
        pingpong = step & (self.modes == _MODES["pingpong"])
        once = step & (self.modes == _MODES["once"])
        turn = pingpong & ((k + self.step_sign < 0) | (k + self.step_sign >= count))
        self.step_sign = np.where(turn, -self.step_sign, self.step_sign)
        k = np.where(loop, (k + 1) % count, k)
        k = np.where(pingpong, k + self.step_sign, k)
        self.targets = np.where(once, k + 1, k)

    # ------------------------------------------------------------------ what is seen
    def bodies(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The body discs: centres ``(N, 2)`` [m], radii ``(N,)`` [m], velocities
        ``(N, 2)`` [m/s] (what collides)."""
        return self.positions.copy(), self.radii, self.velocities.copy()

    def leg_centers(self) -> FloatArray:
        """``(N, 2, 2)`` centres [m] of each person's left and right leg."""
        cfg = self.config
        c, s = np.cos(self.headings), np.sin(self.headings)
        forward = np.stack([c, s], axis=-1)
        left = np.stack([-s, c], axis=-1)
        speed = np.hypot(self.velocities[:, 0], self.velocities[:, 1])
        amplitude = cfg.stride * np.minimum(1.0, speed / self.desired_speeds)
        swing = amplitude * np.sin(np.pi * self.walked / cfg.step_length)
        lateral = cfg.leg_offset * left
        along = swing[:, None] * forward
        return np.stack([self.positions + lateral + along, self.positions - lateral - along], 1)

    def seen(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """What the lidar sees, as discs: the body of ``disc`` people, the two legs of
        ``legs`` people; centres ``(K, 2)`` [m], radii ``(K,)`` [m], velocities ``(K, 2)``
        [m/s]."""
        if not np.any(self.legs):
            return self.bodies()
        body = ~self.legs
        legs = self.leg_centers()[self.legs].reshape(-1, 2)
        centers = np.concatenate((self.positions[body], legs))
        radii = np.concatenate((self.radii[body], np.full(len(legs), self.config.leg_radius)))
        velocities = np.concatenate(
            (self.velocities[body], np.repeat(self.velocities[self.legs], 2, axis=0))
        )
        return centers, radii, velocities

    # ------------------------------------------------------------------ the log
    def log_row(self) -> dict[str, float]:
        """The people's positions [m] and velocities [m/s] as log columns
        (``person<i>_x``, ``person<i>_y``, ``person<i>_vx``, ``person<i>_vy``)."""
        out: dict[str, float] = {}
        for i, ((x, y), (vx, vy)) in enumerate(
            zip(self.positions.tolist(), self.velocities.tolist(), strict=True)
        ):
            out[f"person{i}_x"], out[f"person{i}_y"] = x, y
            out[f"person{i}_vx"], out[f"person{i}_vy"] = vx, vy
        return out


def logged_positions(columns: Mapping[str, FloatArray]) -> FloatArray | None:
    """The people's positions ``(T, N, 2)`` [m] from a log's columns (:meth:`Crowd.log_row`),
    or ``None`` when the log has no people."""
    n = 0
    while f"person{n}_x" in columns:
        n += 1
    if n == 0:
        return None
    xs = np.stack([np.asarray(columns[f"person{i}_x"], dtype=float) for i in range(n)], axis=1)
    ys = np.stack([np.asarray(columns[f"person{i}_y"], dtype=float) for i in range(n)], axis=1)
    return np.stack([xs, ys], axis=-1)


__all__ = [
    "CROWD_STREAM",
    "Crowd",
    "Forces",
    "Walls",
    "anisotropy",
    "disc_repulsion",
    "driving_force",
    "logged_positions",
    "pair_repulsion",
    "wall_repulsion",
]
