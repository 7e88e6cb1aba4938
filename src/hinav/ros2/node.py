"""rclpy nodes: the hinav navigator and a simulated robot (``hinav ros2``).

The navigator node subscribes to ``nav_msgs/Odometry``, ``sensor_msgs/LaserScan`` and a
global path (``nav_msgs/Path``) or a goal (``geometry_msgs/PoseStamped``) and, at the
configured control rate, publishes ``geometry_msgs/Twist`` on ``cmd_vel``, the local path
and the MPC's predicted path (``nav_msgs/Path``, in the odometry's frame). The simulated
robot node runs hinav's simulator in wall-clock time, publishes odometry and scans
(stamped with simulation time), follows ``cmd_vel`` and offers the scenario's global
path (or its goal) once a second. Both only convert messages; the logic is in
:mod:`hinav.ros2.core`.

The laser's pose on the robot is a parameter (``laser_offset``), not a TF lookup: tf2's
Python packages are not published on PyPI.
"""

from __future__ import annotations

import array
import json
import math
import time
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import LaserScan

from hinav._types import FloatArray
from hinav.ros2.config import Ros2NodeConfig, TopicsConfig
from hinav.ros2.core import (
    NavigatorCore,
    SimRobotCore,
    TickResult,
    quaternion_from_yaw,
    yaw_from_quaternion,
)
from hinav.ros2.live import LiveMirror

if TYPE_CHECKING:
    from hinav.viz.live_server import LiveServer

Log = Callable[[str], None]


def _stamp_seconds(stamp: Any) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _set_stamp(stamp: Any, t: float) -> None:
    ns = round(t * 1e9)
    stamp.sec = int(ns // 10**9)
    stamp.nanosec = int(ns % 10**9)


def odom_to_arrays(msg: Any) -> tuple[float, FloatArray, FloatArray]:
    """``(stamp [s], pose (3,), velocity (2,))`` of a ``nav_msgs/Odometry``."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
    tw = msg.twist.twist
    return (
        _stamp_seconds(msg.header.stamp),
        np.array([p.x, p.y, yaw], dtype=float),
        np.array([tw.linear.x, tw.angular.z], dtype=float),
    )


def path_to_points(msg: Any) -> FloatArray:
    """``(N, 2)`` positions [m] of a ``nav_msgs/Path``."""
    pts = [(ps.pose.position.x, ps.pose.position.y) for ps in msg.poses]
    return np.asarray(pts, dtype=float).reshape(-1, 2)


def fill_path(msg: Any, points: FloatArray | None, frame: str, t: float) -> Any:
    """Fill a ``nav_msgs/Path`` with ``points`` ``(N, 2)`` or ``(N, 3)`` (empty if ``None``)."""
    msg.header.frame_id = frame
    _set_stamp(msg.header.stamp, t)
    poses = []
    if points is not None and len(points):
        pts = np.asarray(points, dtype=float)
        if pts.shape[1] >= 3:
            yaw = pts[:, 2]
        elif len(pts) > 1:
            d = np.diff(pts[:, :2], axis=0)
            yaw = np.append(np.arctan2(d[:, 1], d[:, 0]), math.atan2(d[-1, 1], d[-1, 0]))
        else:
            yaw = np.zeros(len(pts))
        for (x, y), a in zip(pts[:, :2], yaw, strict=True):
            ps = PoseStamped()
            ps.header = msg.header
            ps.pose.position.x, ps.pose.position.y = float(x), float(y)
            _, _, qz, qw = quaternion_from_yaw(float(a))
            ps.pose.orientation.z, ps.pose.orientation.w = qz, qw
            poses.append(ps)
    msg.poses = poses
    return msg


def _reliable(depth: int = 10) -> QoSProfile:
    return QoSProfile(depth=depth)


class NavigatorNode(Node):
    """The hinav navigator as a ROS 2 node; see the module docstring.

    Args:
        core: The navigator logic.
        name: Node name.
        live: Mirror the node's topics to Foxglove (``--live``), or ``None``.
    """

    def __init__(
        self, core: NavigatorCore, name: str = "hinav", live: LiveMirror | None = None
    ) -> None:
        super().__init__(name)
        self.core = core
        self.live = live
        topics: TopicsConfig = core.config.topics
        self.topics = topics
        self.frame = "odom"
        self.status = ""
        self.goal_reached = False
        self.create_subscription(Odometry, topics.odom, self._on_odom, _reliable())
        self.create_subscription(LaserScan, topics.scan, self._on_scan, qos_profile_sensor_data)
        self.create_subscription(PathMsg, topics.path, self._on_path, _reliable(1))
        self.create_subscription(PoseStamped, topics.goal, self._on_goal, _reliable(1))
        self.cmd_pub = self.create_publisher(Twist, topics.cmd_vel, _reliable())
        self.local_pub = self.create_publisher(PathMsg, topics.local_path, _reliable())
        self.pred_pub = self.create_publisher(PathMsg, topics.prediction, _reliable())
        self.timer = self.create_timer(1.0 / core.config.control_rate, self._tick)
        self.cycles = 0

    def _on_odom(self, msg: Any) -> None:
        stamp, pose, vel = odom_to_arrays(msg)
        self.frame = msg.header.frame_id or self.frame
        self.core.on_odom(stamp, pose, vel, time.monotonic())
        if self.live is not None:
            self.live.message(self.topics.odom, msg, stamp)
            self.live.odometry(self.frame, pose, stamp)

    def _on_scan(self, msg: Any) -> None:
        ranges = np.frombuffer(msg.ranges, dtype=np.float32).astype(float)
        self.core.on_scan(
            _stamp_seconds(msg.header.stamp),
            ranges,
            float(msg.angle_min),
            float(msg.angle_increment),
            float(msg.range_min),
            float(msg.range_max),
            time.monotonic(),
        )
        if self.live is not None:
            self.live.message(self.topics.scan, msg, _stamp_seconds(msg.header.stamp))

    def _on_path(self, msg: Any) -> None:
        self.core.on_path(path_to_points(msg))
        if self.live is not None:
            self.live.message(self.topics.path, msg, _stamp_seconds(msg.header.stamp))

    def _on_goal(self, msg: Any) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        self.core.on_goal(np.array([p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)]))
        if self.live is not None:
            self.live.message(self.topics.goal, msg, _stamp_seconds(msg.header.stamp))

    def _tick(self) -> None:
        result: TickResult = self.core.tick(time.monotonic())
        self.cycles += 1
        twist = Twist()
        twist.linear.x = float(result.command[0])
        twist.angular.z = float(result.command[1])
        self.cmd_pub.publish(twist)
        t = self.core.odom_time  # paths carry the odometry's time
        if not math.isfinite(t):
            t = self.get_clock().now().nanoseconds * 1e-9
        local = fill_path(PathMsg(), result.local_path, self.frame, t)
        prediction = fill_path(PathMsg(), result.prediction, self.frame, t)
        self.local_pub.publish(local)
        self.pred_pub.publish(prediction)
        if self.live is not None:
            self.live.message(self.topics.cmd_vel, twist, t)
            self.live.message(self.topics.local_path, local, t)
            self.live.message(self.topics.prediction, prediction, t)
            status = result.status + (f": {result.message}" if result.message else "")
            self.live.tick(t, f"t {t:.1f} s | {status} | cmd {twist.linear.x:.2f} m/s")
        if result.status != self.status:
            text = f"status: {result.status}" + (f" ({result.message})" if result.message else "")
            if result.status == "error":
                self.get_logger().error(text)
            else:
                self.get_logger().info(text)
            self.status = result.status
        if result.status == "succeeded":
            self.goal_reached = True


class SimRobotNode(Node):
    """hinav's simulator as a ROS 2 robot; see the module docstring.

    Args:
        core: The simulated robot.
        topics: Topic names (the navigator's).
        send: Offer the global path (``"path"``) or only the goal (``"goal"``).
    """

    def __init__(self, core: SimRobotCore, topics: TopicsConfig, send: str = "path") -> None:
        super().__init__("hinav_sim_robot")
        self.core = core
        self.send = send
        self.period = float(core.scenario.spec.sim.control_period)
        self.odom_pub = self.create_publisher(Odometry, topics.odom, _reliable())
        self.scan_pub = self.create_publisher(LaserScan, topics.scan, _reliable())
        self.path_pub = self.create_publisher(PathMsg, topics.path, _reliable(1))
        self.goal_pub = self.create_publisher(PoseStamped, topics.goal, _reliable(1))
        self.create_subscription(Twist, topics.cmd_vel, self._on_cmd, _reliable())
        self.timer = self.create_timer(self.period, self._tick)
        self.offer_timer = self.create_timer(1.0, self._offer)
        self.finished = False
        self.commands = 0

    def _on_cmd(self, msg: Any) -> None:
        self.commands += 1
        self.core.on_cmd(np.array([msg.linear.x, msg.angular.z]), time.monotonic())

    def _offer(self) -> None:
        t = self.core.obs.time
        if self.send == "path":
            self.path_pub.publish(fill_path(PathMsg(), self.core.global_path.points, "odom", t))
        else:
            goal = np.asarray(self.core.scenario.goal, dtype=float)
            msg = PoseStamped()
            msg.header.frame_id = "odom"
            _set_stamp(msg.header.stamp, t)
            msg.pose.position.x, msg.pose.position.y = float(goal[0]), float(goal[1])
            _, _, qz, qw = quaternion_from_yaw(float(goal[2]) if len(goal) > 2 else 0.0)
            msg.pose.orientation.z, msg.pose.orientation.w = qz, qw
            self.goal_pub.publish(msg)

    def _tick(self) -> None:
        if self.finished:
            return
        obs = self.core.tick(time.monotonic(), cmd_timeout=max(0.5, 5 * self.period))
        t = obs.time
        odom = Odometry()
        odom.header.frame_id = "odom"
        odom.child_frame_id = "base_link"
        _set_stamp(odom.header.stamp, t)
        odom.pose.pose.position.x, odom.pose.pose.position.y = (
            float(obs.pose[0]),
            float(obs.pose[1]),
        )
        _, _, qz, qw = quaternion_from_yaw(float(obs.pose[2]))
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = qz, qw
        odom.twist.twist.linear.x = float(obs.velocity[0])
        odom.twist.twist.angular.z = float(obs.velocity[1])
        self.odom_pub.publish(odom)
        scan = obs.scan
        msg = LaserScan()
        msg.header.frame_id = "laser"
        _set_stamp(msg.header.stamp, t)
        a = scan.angles
        msg.angle_min, msg.angle_max = float(a[0]), float(a[-1])
        msg.angle_increment = float(a[1] - a[0]) if len(a) > 1 else 0.0
        msg.scan_time = self.period
        msg.range_min, msg.range_max = float(scan.range_min), float(scan.range_max)
        msg.ranges = array.array("f", np.asarray(scan.ranges, dtype=np.float32).tobytes())
        self.scan_pub.publish(msg)
        if self.core.done:
            self.finished = True
            self.get_logger().info(f"episode ended: {self.core.status} at t = {t:.1f} s")


def _spin(nodes: list[Node], done: Callable[[], bool], max_wall: float | None) -> bool:
    """Spin until ``done()``, shutdown or ``max_wall`` [s]; returns whether ``done()``."""
    executor = SingleThreadedExecutor()
    for n in nodes:
        executor.add_node(n)
    deadline = math.inf if max_wall is None else time.monotonic() + max_wall
    try:
        while rclpy.ok() and not done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
    return done()


def run_navigator(
    config: Ros2NodeConfig,
    base: FsPath,
    *,
    exit_on_goal: bool = False,
    max_wall: float | None = None,
    live: LiveServer | None = None,
) -> bool:
    """Run the navigator node until shutdown (or the goal, with ``exit_on_goal``).

    Args:
        config: The node's parameters.
        base: The folder relative paths in them are read from.
        exit_on_goal: Return once the goal is reached.
        max_wall: Return after this long [s] of wall clock.
        live: Mirror the node's topics to this Foxglove server (``--live``).

    Returns:
        Whether the goal was reached.
    """
    core = NavigatorCore(config, base)
    rclpy.init(args=[])
    try:
        mirror = None
        if live is not None:
            mirror = LiveMirror(live, config.topics, np.asarray(config.laser_offset, dtype=float))
        node = NavigatorNode(core, live=mirror)
        node.get_logger().info(
            f"hinav navigator up: {config.control_rate:g} Hz, odom {config.topics.odom}, scan "
            f"{config.topics.scan}, path {config.topics.path} / goal {config.topics.goal}"
        )
        _spin([node], (lambda: node.goal_reached) if exit_on_goal else (lambda: False), max_wall)
        if rclpy.ok():  # stop the robot before leaving
            node.cmd_pub.publish(Twist())
        reached = node.goal_reached
        node.destroy_node()
    finally:
        if rclpy.ok():
            rclpy.shutdown()
    return reached


def run_sim_robot(
    core: SimRobotCore,
    *,
    topics: TopicsConfig | None = None,
    send: str = "path",
    result_file: FsPath | None = None,
    max_wall: float | None = None,
) -> dict[str, Any]:
    """Run the simulated robot until its episode ends (or ``max_wall`` [s]).

    Returns:
        The episode's result (``status``, ``time_s``, ``final_pose``, ...), also written
        to ``result_file`` as JSON if given.
    """
    rclpy.init(args=[])
    try:
        node = SimRobotNode(core, topics or TopicsConfig(), send)
        node.get_logger().info(
            f"simulated robot up: scenario {core.scenario.name}, offering its {send}"
        )
        finished = _spin([node], lambda: node.finished, max_wall)
        result = core.result()
        result["commands_received"] = node.commands
        if not finished:
            result["status"] = "wall-timeout" if core.started else "no-commands"
        node.destroy_node()
    finally:
        if rclpy.ok():
            rclpy.shutdown()
    if result_file is not None:
        result_file.write_text(json.dumps(result, indent=2))
    return result


__all__ = [
    "NavigatorNode",
    "SimRobotNode",
    "fill_path",
    "odom_to_arrays",
    "path_to_points",
    "run_navigator",
    "run_sim_robot",
]
