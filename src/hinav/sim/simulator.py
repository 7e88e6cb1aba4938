"""A 2-D kinematic simulator with a Gymnasium-style interface.

``reset(seed=...) -> (observation, info)`` and ``step(command) -> (observation, reward,
terminated, truncated, info)``. A command ``(v, omega)`` [m/s, rad/s] is held for one control
period; the physics runs at a finer step ``dt``: each physics step the actual velocity moves
towards the command within the acceleration limits and is saturated to the speed and
yaw-rate limits (and the steering limit of a bicycle; the drive's response,
:func:`~hinav.core.drive.drive_response`), and the pose is integrated exactly (see
:mod:`hinav.core.models`). After every physics step the footprint is
checked exactly against every obstacle, moving ones at their current position, and against
the world bounds. The lidar is read at the end of each control period.

``terminated`` means the task is over (goal reached or collision); ``truncated`` means the
time limit or the progress checker (``stuck``) ended the episode.

Faults (the scenario's ``faults:``) are applied by a :class:`~hinav.sim.faults.
FaultInjector` at the places they would enter on a robot: the observation (scan and pose
estimate), the drive (delay, saturation), the motion (slip) and the world (an obstacle
appearing in front of the robot). The stack may detect a fault and stop; the episode loop
then ends the episode with :meth:`Simulator.end_episode` and one of the fault statuses.

People (the scenario's ``world.people``) are a :class:`~hinav.sim.crowd.Crowd` stepped
every physics step with the robot's pose, after the robot moved; they are moving discs of
the snapshot, their bodies for the collision checks and what the lidar sees of them
(bodies or legs) for the scans.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.collision import clearance, footprint_collides, out_of_bounds
from hinav.core.drive import Actuation, drive_response
from hinav.core.geometry import wrap_angle, wrap_angle_scalar
from hinav.core.lidar import Lidar, Scan
from hinav.core.observation import Observation
from hinav.core.world import Snapshot
from hinav.errors import NumericalError
from hinav.scenario.spec import Scenario
from hinav.sim.crowd import Crowd
from hinav.sim.faults import FaultInjector


class Status(StrEnum):
    """How an episode ended (``running`` while it goes on); the values are a public
    contract (``metrics.json``'s ``status``): added to, never renamed."""

    RUNNING = "running"
    SUCCEEDED = "succeeded"
    COLLIDED = "collided"
    TIMEOUT = "timeout"
    STUCK = "stuck"
    # the stack detected a fault and stopped safely (hinav.nav.safety.FaultKind)
    SENSOR_FAULT = "sensor_fault"  # no valid scan for too long
    LOCALIZATION_FAULT = "localization_fault"  # a pose estimate not finite, or jumping
    ACTUATION_FAULT = "actuation_fault"  # the drive does not follow the commands
    CONTROLLER_FAULT = "controller_fault"  # the tracker kept failing
    YIELD_TIMEOUT = "yield_timeout"  # yielded to movers longer than sim.progress.max_yield


STRUCK_AT_REST = "struck at rest by a moving obstacle"
"""``collision_reason`` when the robot did not move in the step that ended in contact (a
collision all the same: the status is ``collided``)."""

FAULT_STATUSES = frozenset(
    {
        Status.SENSOR_FAULT,
        Status.LOCALIZATION_FAULT,
        Status.ACTUATION_FAULT,
        Status.CONTROLLER_FAULT,
    }
)
"""The statuses of an episode the stack ended with a safe stop on a detected fault."""


@dataclass
class _ProgressChecker:
    """nav2-style progress checker: the robot must move ``distance`` within ``window``."""

    distance: float
    window: float
    anchor: FloatArray = field(default_factory=lambda: np.zeros(2))
    anchor_time: float = 0.0

    def reset(self, position: FloatArray, time: float) -> None:
        self.anchor = np.array(position[:2], dtype=float)
        self.anchor_time = time

    def hold(self, time: float) -> None:
        """The robot waits for a reason (it yields): the window starts again now."""
        self.anchor_time = time

    def stuck(self, position: FloatArray, time: float) -> bool:
        if np.linalg.norm(position[:2] - self.anchor) >= self.distance:
            self.reset(position, time)
            return False
        return time - self.anchor_time > self.window


class Simulator:
    """Simulates one robot in a scenario's world.

    Args:
        scenario: The scenario (robot, world, start, goal, sensor, sim settings).
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.robot = scenario.robot
        self.world = scenario.world
        self.settings = scenario.spec.sim
        self.lidar = Lidar(scenario.lidar)
        self.actuation = Actuation(
            self.robot.actuation_delay, self.robot.actuation_time_constant, self.settings.dt
        )
        self._progress = _ProgressChecker(
            self.settings.progress.distance, self.settings.progress.time
        )
        self._rng = np.random.default_rng(0)
        self.pose = np.array(scenario.start, dtype=float)
        self.velocity = np.zeros(2)
        self.time = 0.0
        self.status = Status.RUNNING
        self.collision_reason: str | None = None
        self.end_reason: str | None = None
        self._last_distance = 0.0
        self._snap: Snapshot | None = None
        self._snap_key: tuple[float, tuple[int, ...]] | None = None
        self._yield_since: float | None = None
        self._seen: Snapshot | None = None
        self._seen_key: tuple[float, tuple[int, ...]] | None = None
        people = scenario.spec.world.people
        self.crowd: Crowd | None = (
            Crowd(people, scenario.spec.world.crowd, self.world.static_snapshot())
            if people
            else None
        )
        self._robot_radius = self.robot.footprint.circumscribed_radius
        self.faults = FaultInjector(
            scenario.spec.faults, scenario.robot, scenario.spec.sim.control_period
        )

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None) -> tuple[Observation, dict[str, Any]]:
        """Put the robot at the start, at rest, at time 0.

        Args:
            seed: Seeds the simulator's random generator (lidar noise, faults).
        """
        if seed is None:
            seed = self.scenario.spec.seed
        self._rng = np.random.default_rng(np.random.SeedSequence(seed))
        self.faults.reset(seed)
        self.actuation.reset()
        self.pose = np.array(self.scenario.start, dtype=float)
        self.velocity = np.zeros(2)
        self.time = 0.0
        self.status = Status.RUNNING
        self.collision_reason = None
        self.end_reason = None
        self._snap = None
        self._snap_key = None
        self._yield_since = None
        self._seen = None
        self._seen_key = None
        if self.crowd is not None:
            self.crowd.reset(seed)
        self._progress.reset(self.pose, 0.0)
        self._last_distance = self.distance_to_goal()
        obs = self._observe()
        return obs, self._info()

    def step(self, command: FloatArray) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        """Apply ``command`` (v [m/s], omega [rad/s]) for one control period.

        Raises:
            NumericalError: The command is not finite.
        """
        cmd = np.asarray(command, dtype=float).reshape(2)
        if not np.all(np.isfinite(cmd)):
            raise NumericalError(f"non-finite command {cmd.tolist()} at t={self.time:.2f} s")
        if self.status is not Status.RUNNING:
            raise RuntimeError("step() after the episode ended; call reset()")
        cmd = self.robot.model.saturate(cmd)
        self.faults.begin_period(self.time, self.pose)
        for _ in range(self.settings.substeps):
            self._physics_step(self.actuation(self.faults.command(cmd, self.time)))
            if self.status is not Status.RUNNING:
                break
        if self.status is Status.RUNNING:
            if self.time >= self.settings.max_time - 1e-9:
                self.status = Status.TIMEOUT
            elif self._progress.stuck(self.pose, self.time):
                self.status = Status.STUCK
        distance = self.distance_to_goal()
        reward = self._last_distance - distance
        if self.status is Status.COLLIDED:
            reward -= 10.0
        elif self.status is Status.SUCCEEDED:
            reward += 10.0
        self._last_distance = distance
        terminated = self.status in (Status.SUCCEEDED, Status.COLLIDED)
        truncated = self.status in (Status.TIMEOUT, Status.STUCK, Status.YIELD_TIMEOUT)
        return self._observe(), float(reward), terminated, truncated, self._info()

    # ------------------------------------------------------------------ physics
    def _physics_step(self, cmd: FloatArray) -> None:
        dt = self.settings.dt
        self.velocity = drive_response(self.robot.model, self.velocity, cmd, dt)
        slip = self.faults.motion_scale  # the body moves less than the wheels turn
        motion = self.velocity if slip == 1.0 else slip * self.velocity
        before = self.pose
        self.pose = self.robot.model.step(self.pose, motion, dt)
        self.pose[2] = wrap_angle_scalar(float(self.pose[2]))
        if self.crowd is not None:
            self.crowd.step(self.time, dt, self.pose, self._robot_radius)
        self.time = round(self.time + dt, 9)
        snap = self._snapshot()
        if out_of_bounds(self.robot.footprint, self.pose, self.world.bounds):
            self.status = Status.COLLIDED
            self.collision_reason = "left the world bounds"
        elif footprint_collides(self.robot.footprint, self.pose, snap):
            self.status = Status.COLLIDED
            # a robot that did not move this step was run into (by a moving obstacle)
            at_rest = bool(np.array_equal(before, self.pose))
            self.collision_reason = STRUCK_AT_REST if at_rest else "hit an obstacle"
        elif self.goal_reached():
            self.status = Status.SUCCEEDED

    def set_yielding(self, yielding: bool) -> None:
        """Whether the stack yields to a mover this control period (call before
        :meth:`step`): the progress checker waits, up to ``sim.progress.max_yield`` [s]
        without a break, then the episode ends ``yield_timeout``."""
        if not yielding:
            self._yield_since = None
            return
        if self._yield_since is None:
            self._yield_since = self.time
        self._progress.hold(self.time)
        if (
            self.status is Status.RUNNING
            and self.time - self._yield_since > self.settings.progress.max_yield - 1e-9
        ):
            self.status = Status.YIELD_TIMEOUT
            self.end_reason = (
                f"yielded to moving obstacles for {self.time - self._yield_since:.1f} s "
                f"(sim.progress.max_yield)"
            )

    def end_episode(self, status: Status, reason: str) -> None:
        """End a running episode with ``status`` (a fault the stack detected and stopped on).

        Raises:
            ValueError: ``status`` is not one of :data:`FAULT_STATUSES`.
        """
        if status not in FAULT_STATUSES:
            raise ValueError(f"end_episode() takes a fault status, not {status!r}")
        if self.status is Status.RUNNING:
            self.status = status
            self.end_reason = reason

    def goal_reached(self) -> bool:
        goal = self.scenario.goal
        if self.distance_to_goal() > self.settings.goal_tolerance:
            return False
        if self.settings.yaw_tolerance is not None and len(goal) > 2:
            return bool(abs(wrap_angle(self.pose[2] - goal[2])) <= self.settings.yaw_tolerance)
        return True

    def distance_to_goal(self) -> float:
        return float(np.linalg.norm(self.pose[:2] - self.scenario.goal[:2]))

    def clearance(self) -> float:
        """Exact distance [m] from the footprint to the nearest obstacle now."""
        return float(clearance(self.robot.footprint, self.pose, self._snapshot()))

    def _snapshot(self) -> Snapshot:
        """The world at the current time (built once per instant), injected obstacles and
        the people's bodies too: what collides."""
        world = self.faults.world(self.world, self.time)
        key = (self.time, self.faults.world_version)
        if self._snap is None or self._snap_key != key:
            snap = world.snapshot(self.time)
            if self.crowd is not None:
                snap = snap.with_moving_discs(*self.crowd.bodies())
            self._snap = snap
            self._snap_key = key
        return self._snap

    def _seen_snapshot(self) -> Snapshot:
        """The world the lidar sees now: :meth:`_snapshot`, with legs for people who have
        them (built once per instant)."""
        if self.crowd is None or not np.any(self.crowd.legs):
            return self._snapshot()
        key = (self.time, self.faults.world_version)
        if self._seen is None or self._seen_key != key:
            world = self.faults.world(self.world, self.time)
            self._seen = world.snapshot(self.time).with_moving_discs(*self.crowd.seen())
            self._seen_key = key
        return self._seen

    # ------------------------------------------------------------------ sensing
    def _observe(self) -> Observation:
        scan = self.scan()
        obs = Observation(
            time=self.time, pose=self.pose.copy(), velocity=self.velocity.copy(), scan=scan
        )
        return self.faults.observe(obs)

    def scan(self) -> Scan:
        return self.lidar.scan(self._seen_snapshot(), self.pose, self._rng, time=self.time)

    def _info(self) -> dict[str, Any]:
        return {
            "status": str(self.status),
            "time": self.time,
            "distance_to_goal": self.distance_to_goal(),
            "collision_reason": self.collision_reason,
            "end_reason": self.end_reason,
        }

    @property
    def rng(self) -> np.random.Generator:
        return self._rng
