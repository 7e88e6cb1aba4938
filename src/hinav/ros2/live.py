"""The navigator node's topics in Foxglove without ROS tooling (``hinav ros2 --live``).

:class:`LiveMirror` hands every message the navigator node receives (odometry, scans,
the global path, a goal) and publishes (``cmd_vel``, the local path, the MPC's
prediction) to a :class:`~hinav.viz.live_server.LiveServer` on the same topic names, in
the CDR the node got or sent (``rclpy.serialization``), and adds what a view needs and
the node does not publish: ``/tf`` (the odometry's frame to ``base_link`` from each
odometry message, ``base_link`` to ``laser`` from ``laser_offset``) and ``/nav_status``
(``std_msgs/msg/String``: the node's status each tick). The global path and the goal
are latched. A topic no client subscribes to is not serialised a second time.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.ros2.config import TopicsConfig
from hinav.viz.live_server import LiveServer
from hinav.viz.rosmsgs import BASE_FRAME, LASER_FRAME, RosMessages, nanoseconds

STATUS_TOPIC = "/nav_status"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"


class LiveMirror:
    """Mirrors the navigator node's topics to ``server``.

    Args:
        server: The Foxglove server.
        topics: The node's topic names.
        laser_offset: ``(3,)`` the laser's pose on the robot (x [m], y [m], yaw [rad]).
        serialize: A ROS message -> its CDR bytes (default: ``rclpy``'s).
    """

    def __init__(
        self,
        server: LiveServer,
        topics: TopicsConfig,
        laser_offset: FloatArray,
        *,
        serialize: Callable[[Any], bytes] | None = None,
    ) -> None:
        if serialize is None:
            from rclpy.serialization import serialize_message

            serialize = serialize_message
        self.server = server
        self._serialize = serialize
        self._msgs = RosMessages(server.typestore)
        self.types = {
            topics.odom: "nav_msgs/msg/Odometry",
            topics.scan: "sensor_msgs/msg/LaserScan",
            topics.path: "nav_msgs/msg/Path",
            topics.goal: "geometry_msgs/msg/PoseStamped",
            topics.cmd_vel: "geometry_msgs/msg/Twist",
            topics.local_path: "nav_msgs/msg/Path",
            topics.prediction: "nav_msgs/msg/Path",
            TF_TOPIC: "tf2_msgs/msg/TFMessage",
            TF_STATIC_TOPIC: "tf2_msgs/msg/TFMessage",
            STATUS_TOPIC: "std_msgs/msg/String",
        }
        self.latched = {topics.path, topics.goal}
        self.odom_topic = topics.odom
        for topic, msgtype in self.types.items():
            server.advertise(topic, msgtype)
        tf = self._msgs.transform(0.0, BASE_FRAME, LASER_FRAME, np.asarray(laser_offset))
        tf_type = self._msgs.store.types["tf2_msgs/msg/TFMessage"]
        server.latch(TF_STATIC_TOPIC, server.encode(tf_type(transforms=[tf])), 0)

    def message(self, topic: str, msg: Any, stamp: float) -> None:
        """The node received or published ``msg`` on ``topic``, stamped ``stamp`` [s]."""
        ns = nanoseconds(stamp) if np.isfinite(stamp) else 0
        if topic in self.latched:
            self.server.latch(topic, self._serialize(msg), ns)
        elif self.server.wants(topic):
            self.server.send(topic, self._serialize(msg), ns)

    def odometry(self, frame: str, pose: FloatArray, stamp: float) -> None:
        """``/tf`` from odometry: ``frame`` -> ``base_link`` at ``pose`` ``(3,)`` [m, rad]."""
        if not self.server.wants(TF_TOPIC):
            return
        tf = self._msgs.transform(stamp, frame, BASE_FRAME, pose)
        msg = self._msgs.store.types["tf2_msgs/msg/TFMessage"](transforms=[tf])
        self.server.send(TF_TOPIC, self.server.encode(msg), nanoseconds(stamp))

    def tick(self, stamp: float, status: str) -> None:
        """Once per control tick: the latched topics to new subscribers, the clock, the
        node's ``status`` line, at ``stamp`` [s] (the odometry's time)."""
        self.server.refresh()
        if not np.isfinite(stamp):
            return
        ns = nanoseconds(stamp)
        self.server.broadcast_time(ns)
        if self.server.wants(STATUS_TOPIC):
            msg = self._msgs.store.types["std_msgs/msg/String"](data=status)
            self.server.send(STATUS_TOPIC, self.server.encode(msg), ns)
        self.server.summary.cycles += 1


__all__ = ["STATUS_TOPIC", "LiveMirror"]
