"""The navigator and the simulated robot as ROS-free state machines.

:class:`NavigatorCore` is what ``hinav ros2 --params`` runs: it takes odometry, scans and
a global path (or a goal pose) as plain arrays and, each control tick, returns the command
and the paths to publish. :class:`SimRobotCore` is the simulated robot of ``hinav ros2
--sim-robot``: hinav's :class:`~hinav.sim.simulator.Simulator` stepped once per tick
with the latest command. The rclpy nodes (:mod:`hinav.ros2.node`) only convert messages,
so this logic is tested without ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.config import validate
from hinav.core.lidar import Scan
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.errors import HinavError, InputError
from hinav.io.mapio import load_map
from hinav.nav.navigator import Navigator
from hinav.ros2.config import Ros2NodeConfig
from hinav.scenario.spec import (
    Scenario,
    ScenarioSpec,
    build_scenario,
    load_scenario,
    resolve_map,
)
from hinav.scenario.stack import build_navigator, resolve_global_path


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw [rad] of a quaternion (rotation about z; roll and pitch ignored)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of a rotation by ``yaw`` [rad] about z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


@dataclass
class TickResult:
    """What the navigator publishes after one control tick.

    Attributes:
        command: ``(2,)`` (v [m/s], omega [rad/s]).
        local_path: ``(M, 2)`` the local path in use [m], or ``None`` (none: publish empty).
        prediction: ``(N, 3)`` MPC predicted poses, or ``None``.
        status: ``idle`` (no goal), ``waiting`` (no odometry or scan yet), ``stale``,
            ``navigating``, ``succeeded`` or ``error``.
        message: A one-line explanation for ``error`` (and state changes).
    """

    command: FloatArray
    local_path: FloatArray | None = None
    prediction: FloatArray | None = None
    status: str = "idle"
    message: str = ""


@dataclass
class _Latest:
    time: float = -math.inf  # message stamp [s]
    wall: float = -math.inf  # arrival [s]
    data: Any = None


@dataclass
class NavigatorCore:
    """The ROS-free navigator; see the module docstring.

    Args:
        config: The node's parameters.
        base: Directory for the params file's relative paths.
    """

    config: Ros2NodeConfig
    base: FsPath = field(default_factory=FsPath.cwd)
    source: FsPath | None = None

    def __post_init__(self) -> None:
        cfg = self.config
        sections: dict[str, Any] = {}
        if cfg.scenario is not None:
            ref = FsPath(cfg.scenario)
            target: str | FsPath = cfg.scenario
            if not ref.is_absolute() and (self.base / ref).exists():
                target = self.base / ref
            try:
                scn = load_scenario(target)
            except InputError as exc:
                raise InputError(
                    f"{exc} (resolved against {self.base.resolve()})",
                    source=self.source if self.source is not None else "params",
                    field="scenario",
                ) from None
            spec = scn.spec.model_dump()
            sections = {k: spec[k] for k in ("robot", "planner", "controller")}
            for k in ("planner", "controller"):
                sections[k] = {kk: v for kk, v in sections[k].items() if v is not None}
        for key in ("robot", "planner", "controller"):
            value = getattr(cfg, key)
            if value is not None:
                sections[key] = value
        self.sections = sections
        self._odom = _Latest()
        self._scan = _Latest()
        self.navigator: Navigator | None = None
        self.goal: FloatArray | None = None
        self.path_points: FloatArray | None = None
        self._pending: tuple[str, FloatArray] | None = None
        self._goal_msg: FloatArray | None = None
        self.succeeded = False
        self.last_error = ""
        self.scenario: Scenario | None = None
        # Validate everything once now, so that a bad params file fails at start-up: the
        # sections on an empty world, and the map (a goal pose is planned on it later).
        line = np.array([[0.0, 0.0], [1.0, 0.0]])
        data = self._spec_data(np.zeros(3), line[1], line)
        data.pop("world", None)
        src = self.source if self.source is not None else "params"
        spec = validate(ScenarioSpec, data, source=src)
        try:
            build_navigator(build_scenario(spec, source=None), global_path=Path(line))
        except InputError as exc:
            if exc.source is not None:
                raise
            raise InputError(exc.reason, source=src, field=exc.field) from None
        if self.config.map is not None:
            load_map(self._map_path())

    @property
    def odom_time(self) -> float:
        """Stamp [s] of the latest odometry (``-inf`` before the first)."""
        return self._odom.time

    # ------------------------------------------------------------------ inputs
    def on_odom(self, stamp: float, pose: FloatArray, velocity: FloatArray, wall: float) -> None:
        """Odometry: ``pose`` (3,) [m, m, rad] and ``velocity`` (v [m/s], omega [rad/s])."""
        self._odom = _Latest(
            float(stamp), float(wall), (np.asarray(pose, float), np.asarray(velocity, float))
        )

    def on_scan(
        self,
        stamp: float,
        ranges: FloatArray,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        wall: float,
    ) -> None:
        """A laser scan (sensor_msgs/LaserScan's fields)."""
        r = np.asarray(ranges, dtype=float)
        angles = angle_min + angle_increment * np.arange(len(r))
        self._scan = _Latest(float(stamp), float(wall), (r, angles, range_min, range_max))

    def on_path(self, points: FloatArray) -> None:
        """A global path ``(N, 2)`` [m] to follow (its last point is the goal)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) == 0:
            self.cancel("empty path: stopped")
            return
        same = self.path_points is not None and self.path_points.shape == pts.shape
        if same and np.allclose(self.path_points, pts, atol=1e-6):  # type: ignore[arg-type]
            return  # the same path again (a latched or repeated publisher)
        if (
            self.goal is not None
            and self.navigator is not None
            and np.linalg.norm(self.goal[:2] - pts[-1]) < self.config.min_replan_distance
        ):
            return
        self._pending = ("path", pts)

    def on_goal(self, goal: FloatArray) -> None:
        """A goal pose ``(3,)`` [m, m, rad]: plan on the map if given, else a straight line."""
        g = np.asarray(goal, dtype=float).reshape(3)
        if self._goal_msg is not None and np.allclose(self._goal_msg, g, atol=1e-6):
            return  # the same goal again (a latched or repeated publisher)
        self._goal_msg = g
        self._pending = ("goal", g)

    def cancel(self, message: str = "cancelled") -> None:
        self.navigator = None
        self.goal = None
        self.path_points = None
        self._pending = None
        self._goal_msg = None
        self.last_error = message

    # ------------------------------------------------------------------ building
    def _spec_data(
        self, start: FloatArray, goal: FloatArray, points: FloatArray | None
    ) -> dict[str, Any]:
        data: dict[str, Any] = {
            "name": "ros2",
            "start": [float(v) for v in start[:3]],
            "goal": [float(v) for v in goal[:2]],
            "sim": {
                "control_period": 1.0 / self.config.control_rate,
                "dt": 1.0 / self.config.control_rate,
                "goal_tolerance": self.config.goal_tolerance,
            },
        }
        data.update(self.sections)
        if points is not None:
            data["global_path"] = {"points": [[float(x), float(y)] for x, y in points]}
        if self.config.map is not None:
            data["world"] = {"map": str(self._map_path())}
        return data

    def _map_path(self) -> FsPath:
        return resolve_map(str(self.config.map), self.base.resolve())

    def _build(self, kind: str, value: FloatArray, pose: FloatArray) -> None:
        points: FloatArray | None
        if kind == "path":
            points = value
            if len(points) == 1 or np.linalg.norm(points[-1] - points[0]) < 1e-9:
                points = np.vstack([pose[:2], points[-1:]])
            goal = points[-1]
        else:
            goal = value[:2]
            points = None if self.config.map is not None else np.vstack([pose[:2], goal])
        spec = validate(ScenarioSpec, self._spec_data(pose, goal, points), source="ros2 goal")
        scn = build_scenario(spec, source=None)
        gp = resolve_global_path(scn)  # the path received, resampled, or A* on the map
        self.scenario = scn
        self.navigator = build_navigator(scn, global_path=gp)
        self.goal = np.asarray(goal, dtype=float)
        self.path_points = value if kind == "path" else gp.points
        self.succeeded = False
        self.last_error = ""

    # ------------------------------------------------------------------ control
    def tick(self, wall: float) -> TickResult:
        """One control cycle at wall-clock time ``wall`` [s]."""
        stop = np.zeros(2)
        if self._odom.data is None or self._scan.data is None:
            return TickResult(stop, status="waiting", message="waiting for odometry and a scan")
        pose, velocity = self._odom.data
        if self._pending is not None:
            kind, value = self._pending
            self._pending = None
            try:
                self._build(kind, value, pose)
            except (HinavError, ValueError) as exc:
                self.cancel(f"cannot follow the new {kind}: {exc}")
                return TickResult(stop, status="error", message=self.last_error)
        if self.navigator is None or self.goal is None:
            status = "succeeded" if self.succeeded else "idle"
            return TickResult(stop, status=status, message=self.last_error)
        if wall - self._odom.wall > self.config.odom_timeout:
            return TickResult(stop, status="stale", message="odometry is stale: stopped")
        if wall - self._scan.wall > self.config.scan_timeout:
            return TickResult(stop, status="stale", message="scan is stale: stopped")
        if np.linalg.norm(pose[:2] - self.goal[:2]) <= self.config.goal_tolerance:
            self.navigator = None
            self.succeeded = True
            return TickResult(stop, status="succeeded", message="goal reached")
        ranges, angles, range_min, range_max = self._scan.data
        scan = Scan.from_arrays(
            ranges,
            angles,
            pose=pose,
            range_max=float(range_max),
            range_min=float(range_min),
            offset=self.config.laser_offset,
            time=self._odom.time,
        )
        obs = Observation(time=self._odom.time, pose=pose, velocity=velocity, scan=scan)
        try:
            cycle = self.navigator.step(obs)
        except (HinavError, ValueError) as exc:
            self.cancel(f"navigation failed: {exc}")
            return TickResult(stop, status="error", message=self.last_error)
        ref = cycle.reference
        local = ref.path.points if ref.kind == "local" else None
        return TickResult(
            command=np.asarray(cycle.command, dtype=float),
            local_path=local,
            prediction=cycle.tracker.prediction,
            status="navigating",
        )


class SimRobotCore:
    """A simulated robot for ROS: the scenario's simulator stepped once per tick.

    The simulation holds still at time 0 until the first non-zero command arrives, so the
    progress checker does not run while the navigator starts; after that every tick
    steps one control period with the latest command (zero when none arrived within
    ``cmd_timeout`` seconds of wall time).

    Args:
        scenario: The scenario (world, robot, start, goal, global path).
        seed: Simulator seed (lidar noise).
    """

    def __init__(self, scenario: Scenario, seed: int | None = None) -> None:
        from hinav.sim.simulator import Simulator

        self.scenario = scenario
        self.sim = Simulator(scenario)
        self.obs, _ = self.sim.reset(seed=seed)
        self.command = np.zeros(2)
        self.command_wall = -math.inf
        self.started = False
        self.done = False
        self.global_path = resolve_global_path(scenario)

    def on_cmd(self, command: FloatArray, wall: float) -> None:
        self.command = np.asarray(command, dtype=float).reshape(2)
        self.command_wall = float(wall)
        if np.all(np.isfinite(self.command)) and np.any(self.command != 0.0):
            self.started = True  # the navigator is up and wants to move

    def tick(self, wall: float, cmd_timeout: float = 0.5) -> Observation:
        """Advance one control period (once started); returns the new observation."""
        if self.done or not self.started:
            return self.obs
        cmd = self.command if wall - self.command_wall <= cmd_timeout else np.zeros(2)
        if not np.all(np.isfinite(cmd)):
            cmd = np.zeros(2)
        self.obs, _, terminated, truncated, _ = self.sim.step(cmd)
        self.done = bool(terminated or truncated)
        return self.obs

    @property
    def status(self) -> str:
        return str(self.sim.status)

    def result(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "time_s": self.sim.time,
            "final_pose": self.sim.pose.tolist(),
            "distance_to_goal": self.sim.distance_to_goal(),
            "collision_reason": self.sim.collision_reason,
        }


def load_sim_scenario(name: str | FsPath) -> Scenario:
    """The scenario of ``--sim-robot`` (a file or a built-in name)."""
    try:
        return load_scenario(name)
    except InputError:
        raise
    except HinavError as exc:  # pragma: no cover - load_scenario raises InputError
        raise InputError(str(exc), source=str(name)) from None


__all__ = [
    "NavigatorCore",
    "SimRobotCore",
    "TickResult",
    "quaternion_from_yaw",
    "yaw_from_quaternion",
]
