"""Fault injection: what goes wrong on a real robot, driven by a scenario's ``faults:``.

The simulator owns one :class:`FaultInjector` and calls it at four places, so that every
fault enters where it would on a robot, and the navigation stack sees only its effects:

* **observation** (:meth:`FaultInjector.observe`, each control period): the lidar scan and
  the pose estimate the stack receives. Lidar: extra Gaussian range noise; *beam dropout*
  (a beam reads ``nan``: an invalid measurement, unlike ``inf``, "nothing in range");
  *scan dropout* and *outages* (no new scan is delivered: the stack keeps the last one it
  got, with its old time stamp, as a ROS subscriber would); *spurious points* (a beam
  returns a phantom hit at a random range). Pose: white Gaussian noise, *jumps* (the
  estimate shifts by ``jump_size`` in a random direction and stays shifted, as a
  relocalisation does) and ``nan`` estimates. A scan taken while the pose estimate is off
  is expressed in the estimate's frame (its world points move with the error, as they
  would on a robot), so the relative geometry of scan and robot stays true.
* **drive** (:meth:`FaultInjector.command`, each physics step): an *actuation delay*
  (commands take effect ``delay`` seconds late) and *saturation* (the drive reaches only a
  share of the speed and yaw-rate limits, from ``saturation_from``).
* **motion** (:attr:`FaultInjector.motion_scale`, each control period): *slip*, the body
  moves ``1 - U(0, slip)`` of what the wheels turn; odometry still reports the wheels.
* **world** (:meth:`FaultInjector.world`): an *obstacle appearing* right in front of the
  robot (``distance`` beyond its footprint, along its heading) at a given time or with a
  probability per control cycle, for ``duration`` seconds or for good. It is a real
  obstacle: the lidar sees it and touching it is a collision.

MPC failures and deadline misses (:meth:`FaultInjector.tracker_failures`) go through the
tracker's own hook (:meth:`~hinav.control.mpc.tracker.MPCTracker.fail_next`), which the
episode loop calls; a tracker without the hook (PID) is not affected.

Randomness: the injector draws from its own generator,
``SeedSequence(seed, spawn_key=(FAULT_STREAM,))`` of the episode seed, so the simulator's
lidar-noise stream is the same with and without faults, and the same seed gives the same
faults bit for bit. With no fault configured the injector draws nothing and returns its
inputs unchanged: episodes are exactly those of a simulator without it.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from hinav._types import FloatArray
from hinav.core.collision import clearance
from hinav.core.geometry import wrap_angle
from hinav.core.lidar import Scan
from hinav.core.models import Footprint, Robot
from hinav.core.observation import Observation
from hinav.core.world import CircleObstacle, World
from hinav.scenario.faults import (
    ActuationFaults,
    AppearingObstacle,
    FaultsConfig,
    LidarFaults,
    MPCFaults,
    PoseFaults,
)

FAULT_STREAM = 0xFA0175
"""Spawn key of the faults' random stream (independent of the simulator's own)."""

# ============================================================================ runtime


@dataclass
class _Appearing:
    """State of one appearing obstacle."""

    spec: AppearingObstacle
    center: FloatArray | None = None  # where it was placed
    since: float = math.inf  # when it appeared [s]
    done: bool = False  # placed (or given up)


def _front_extent(footprint: Footprint) -> float:
    """Distance [m] from the body origin to the footprint's front (largest x)."""
    if footprint.radius is not None:
        return float(footprint.radius)
    assert footprint.polygon is not None
    return float(np.max(footprint.polygon[:, 0]))


def _transform(pose_from: FloatArray, pose_to: FloatArray, target: FloatArray) -> FloatArray:
    """Apply to ``target`` (3,) the rigid motion that maps ``pose_from`` onto ``pose_to``."""
    dyaw = float(pose_to[2] - pose_from[2])
    c, s = math.cos(dyaw), math.sin(dyaw)
    dx, dy = target[0] - pose_from[0], target[1] - pose_from[1]
    return np.array([pose_to[0] + c * dx - s * dy, pose_to[1] + s * dx + c * dy, target[2] + dyaw])


class FaultInjector:
    """Applies a :class:`FaultsConfig` to one simulated episode; see the module docstring.

    Args:
        config: The faults.
        robot: The robot (limits for saturation, footprint for placing obstacles).
        control_period: T [s].
    """

    def __init__(self, config: FaultsConfig, robot: Robot, control_period: float) -> None:
        self.config = config
        self.robot = robot
        self.period = float(control_period)
        self.active = config.active
        self.reset(0)

    def reset(self, seed: int) -> None:
        """Forget the last episode and seed the fault stream from the episode ``seed``."""
        self._rng = np.random.default_rng(
            np.random.SeedSequence(int(seed), spawn_key=(FAULT_STREAM,))
        )
        self._delivered: Scan | None = None
        self._offset = np.zeros(3)  # accumulated pose jumps (x, y, yaw)
        self._nan_until = -math.inf
        self._jumps_due = sorted(self.config.pose.jump_at)
        self._nans_due = sorted(self.config.pose.nan_at)
        self._queue: deque[tuple[float, FloatArray]] = deque()
        self._applied = np.zeros(2)
        self.motion_scale = 1.0
        self._obstacles = [_Appearing(spec=o) for o in self.config.obstacles]
        self._world_key: tuple[int, ...] = ()
        self._world: World | None = None
        self._base: World | None = None
        self._info: dict[str, float] = {}
        self._mpc_kind = 0.0

    # ------------------------------------------------------------------ helpers
    def _on(self, time: float) -> bool:
        return self.active and time >= self.config.start - 1e-9

    @property
    def world_version(self) -> tuple[int, ...]:
        """Changes whenever an injected obstacle appears or vanishes."""
        return self._world_key

    # ------------------------------------------------------------------ world
    def begin_period(self, time: float, pose: FloatArray) -> None:
        """Start of a control period at ``time`` [s], the robot at ``pose`` (true, (3,)):
        obstacles appear or vanish, and this period's slip is drawn."""
        if not self._on(time):
            return
        cfg = self.config
        if cfg.actuation.slip > 0:
            self.motion_scale = 1.0 - float(self._rng.uniform(0.0, cfg.actuation.slip))
        for ob in self._obstacles:
            if ob.done:
                continue
            spec = ob.spec
            due = (
                time >= spec.time - 1e-9
                if spec.time is not None
                else bool(self._rng.random() < spec.probability)
            )
            if not due:
                continue
            ob.done = True
            ahead = _front_extent(self.robot.footprint) + spec.distance + spec.radius
            c, s = math.cos(pose[2]), math.sin(pose[2])
            center = np.array(
                [pose[0] + c * ahead - s * spec.lateral, pose[1] + s * ahead + c * spec.lateral]
            )
            disc = World(
                bounds=(-math.inf, -math.inf, math.inf, math.inf),
                circles=(
                    CircleObstacle(center=(float(center[0]), float(center[1])), radius=spec.radius),
                ),
            )
            # never on the robot: such a fault could not be avoided by any stack
            if clearance(self.robot.footprint, pose, disc.static_snapshot()) > 1e-6:
                ob.center = center
                ob.since = time
        self._update_world_key(time)

    def _present(self, time: float) -> list[_Appearing]:
        out = []
        for ob in self._obstacles:
            if ob.center is None or time < ob.since:
                continue
            if ob.spec.duration is not None and time >= ob.since + ob.spec.duration - 1e-9:
                continue
            out.append(ob)
        return out

    def _update_world_key(self, time: float) -> None:
        present = {id(ob) for ob in self._present(time)}
        key = tuple(i for i, ob in enumerate(self._obstacles) if id(ob) in present)
        if key != self._world_key:
            self._world_key = key
            self._world = None

    def world(self, base: World, time: float) -> World:
        """The world at ``time`` [s]: ``base`` plus the injected obstacles present then."""
        if not self._obstacles:
            return base
        self._update_world_key(time)
        if not self._world_key:
            return base
        if self._world is None or self._base is not base:
            extra = tuple(
                CircleObstacle(
                    center=(float(ob.center[0]), float(ob.center[1])), radius=ob.spec.radius
                )
                for ob in self._present(time)
                if ob.center is not None
            )
            self._world = replace(base, circles=base.circles + extra)
            self._base = base
        return self._world

    # ------------------------------------------------------------------ drive
    def command(self, command: FloatArray, time: float) -> FloatArray:
        """The command the drive applies at ``time`` [s] when ``command`` (2,) is sent."""
        if not self.active:
            return command
        act = self.config.actuation
        on = self._on(time)
        out = command
        if act.delay > 0:
            # the queue fills before ``start`` too, so the delay sets in without a jump
            self._queue.append((time, np.asarray(command, dtype=float).copy()))
            while self._queue and self._queue[0][0] <= time - act.delay + 1e-9:
                self._applied = self._queue.popleft()[1]
            if on:
                out = self._applied
        if act.saturated and on and time >= act.saturation_from - 1e-9:
            lim = self.robot.limits
            v = float(
                np.clip(out[0], act.speed_scale * lim.min_speed, act.speed_scale * lim.max_speed)
            )
            w_max = act.yaw_rate_scale * lim.max_yaw_rate
            out = np.array([v, float(np.clip(out[1], -w_max, w_max))])
        return out

    # ------------------------------------------------------------------ MPC
    def tracker_failures(self, time: float) -> int:
        """How many of the next solves to report failed (0 or 1), drawn for this cycle."""
        self._mpc_kind = 0.0
        mpc = self.config.mpc
        if not (self._on(time) and mpc.active):
            return 0
        fail = bool(self._rng.random() < mpc.failure_rate)
        miss = bool(self._rng.random() < mpc.deadline_miss_rate)
        self._mpc_kind = 1.0 if fail else (2.0 if miss else 0.0)
        return int(fail or miss)

    # ------------------------------------------------------------------ observation
    def observe(self, obs: Observation) -> Observation:
        """The observation the stack receives instead of the true ``obs``."""
        if not self._on(obs.time):
            self._delivered = obs.scan
            if self.active:
                self._info = self._blank_info(obs)
            return obs
        rng = self._rng
        info = self._blank_info(obs)
        pose = self._estimate(obs.pose, obs.time, info)
        scan = self._scan(obs.scan, obs.time, info)
        if not np.array_equal(pose, obs.pose):
            scan = self._repose(scan, obs.pose, pose)
        lidar = self.config.lidar
        dropped = bool(lidar.scan_dropout > 0 and rng.random() < lidar.scan_dropout) or any(
            start - 1e-9 <= obs.time < end for start, end in lidar.outages
        )
        if dropped:
            info["fault_scan"] = 1.0
            if self._delivered is not None:
                scan = self._delivered
            else:  # nothing delivered yet: a scan of invalid beams
                scan = Scan(
                    time=obs.time,
                    pose=pose,
                    sensor_pose=scan.sensor_pose,
                    angles=scan.angles,
                    ranges=np.full(len(scan.angles), np.nan),
                    range_max=scan.range_max,
                    range_min=scan.range_min,
                )
        self._delivered = scan
        info["est_x"], info["est_y"], info["est_yaw"] = (float(v) for v in pose)
        self._info = info
        return Observation(time=obs.time, pose=pose, velocity=obs.velocity.copy(), scan=scan)

    def _blank_info(self, obs: Observation) -> dict[str, float]:
        return {
            "fault_scan": 0.0,
            "fault_beams": 0.0,
            "fault_spurious": 0.0,
            "fault_pose_nan": 0.0,
            "fault_pose_offset": float(np.hypot(self._offset[0], self._offset[1])),
            "fault_mpc": self._mpc_kind,
            "fault_obstacles": float(len(self._present(obs.time))),
            "fault_slip": 1.0 - self.motion_scale,
            "est_x": float(obs.pose[0]),
            "est_y": float(obs.pose[1]),
            "est_yaw": float(obs.pose[2]),
        }

    def _estimate(self, true_pose: FloatArray, time: float, info: dict[str, float]) -> FloatArray:
        pf = self.config.pose
        rng = self._rng
        pose = np.array(true_pose, dtype=float)
        if not pf.active:
            return pose
        jump = False
        while self._jumps_due and time >= self._jumps_due[0] - 1e-9:
            self._jumps_due.pop(0)
            jump = True
        if pf.jump_probability > 0 and rng.random() < pf.jump_probability:
            jump = True
        if jump:
            angle = float(rng.uniform(-math.pi, math.pi))
            self._offset[:2] += pf.jump_size * np.array([math.cos(angle), math.sin(angle)])
        nan = False
        while self._nans_due and time >= self._nans_due[0] - 1e-9:
            self._nans_due.pop(0)
            nan = True
        if pf.nan_probability > 0 and rng.random() < pf.nan_probability:
            nan = True
        if nan:
            self._nan_until = max(self._nan_until, time + pf.nan_duration)
        pose += self._offset
        if pf.noise_std > 0:
            pose[:2] += rng.normal(0.0, pf.noise_std, size=2)
        if pf.yaw_noise_std > 0:
            pose[2] += rng.normal(0.0, pf.yaw_noise_std)
        pose[2] = float(wrap_angle(pose[2]))
        info["fault_pose_offset"] = float(np.hypot(self._offset[0], self._offset[1]))
        if time <= self._nan_until + 1e-9:
            info["fault_pose_nan"] = 1.0
            return np.full(3, np.nan)
        return pose

    def _scan(self, scan: Scan, time: float, info: dict[str, float]) -> Scan:
        lf = self.config.lidar
        if not (lf.noise_std or lf.beam_dropout or lf.spurious):
            return scan
        rng = self._rng
        ranges = np.array(scan.ranges, dtype=float)
        n = len(ranges)
        if lf.noise_std > 0:
            noise = rng.normal(0.0, lf.noise_std, size=n)
            ok = np.isfinite(ranges)
            ranges[ok] = np.clip(ranges[ok] + noise[ok], scan.range_min, scan.range_max)
        if lf.spurious > 0:
            ghost = rng.random(n) < lf.spurious
            phantom = rng.uniform(max(scan.range_min, 1e-3), scan.range_max, size=n)
            ranges[ghost] = phantom[ghost]
            info["fault_spurious"] = float(np.count_nonzero(ghost))
        if lf.beam_dropout > 0:
            lost = rng.random(n) < lf.beam_dropout
            ranges[lost] = np.nan
            info["fault_beams"] = float(np.count_nonzero(lost))
        return Scan(
            time=scan.time,
            pose=scan.pose,
            sensor_pose=scan.sensor_pose,
            angles=scan.angles,
            ranges=ranges,
            range_max=scan.range_max,
            range_min=scan.range_min,
        )

    @staticmethod
    def _repose(scan: Scan, true_pose: FloatArray, estimate: FloatArray) -> Scan:
        """The scan expressed in the frame of the pose ``estimate`` (its points move with it)."""
        if not np.all(np.isfinite(estimate)):
            sensor = np.full(3, np.nan)
        else:
            sensor = _transform(true_pose, estimate, scan.sensor_pose)
        return Scan(
            time=scan.time,
            pose=estimate,
            sensor_pose=sensor,
            angles=scan.angles,
            ranges=scan.ranges,
            range_max=scan.range_max,
            range_min=scan.range_min,
        )

    def cycle_info(self) -> dict[str, float]:
        """This cycle's faults for the log (empty when no fault is configured)."""
        if not self.active:
            return {}
        return dict(self._info, fault_mpc=self._mpc_kind)


__all__ = [
    "FAULT_STREAM",
    "ActuationFaults",
    "AppearingObstacle",
    "FaultInjector",
    "FaultsConfig",
    "LidarFaults",
    "MPCFaults",
    "PoseFaults",
]
