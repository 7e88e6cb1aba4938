"""`hinav ros2 --live`: the navigator node's topics mirrored to a Foxglove client, no ROS.

The mirror is fed rosbags messages serialised by rosbags (in the node, rclpy's CDR of the
same definitions); a ``websockets`` client subscribes and decodes what arrives.
"""

from __future__ import annotations

import json
import struct
import time
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("foxglove")
pytest.importorskip("rosbags")
ws_client = pytest.importorskip("websockets.sync.client")

from hinav.ros2.config import TopicsConfig  # noqa: E402
from hinav.ros2.live import STATUS_TOPIC, LiveMirror  # noqa: E402
from hinav.viz.live_server import LiveServer  # noqa: E402
from hinav.viz.rosmsgs import RosMessages  # noqa: E402


def subscribe_all(ws: Any, wanted: int) -> tuple[list[str], dict[str, str]]:
    """Subscribe to every advertised channel; ``(topics by subscription id, types)``."""
    channels: dict[str, dict[str, Any]] = {}
    while len(channels) < wanted:
        msg = ws.recv(timeout=10)
        if isinstance(msg, str) and json.loads(msg)["op"] == "advertise":
            channels.update({c["topic"]: c for c in json.loads(msg)["channels"]})
    topics = sorted(channels)
    subs = [{"id": i, "channelId": channels[t]["id"]} for i, t in enumerate(topics)]
    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
    return topics, {t: c["schemaName"] for t, c in channels.items()}


def collect(ws: Any, topics: list[str], until: float) -> dict[str, list[tuple[int, bytes]]]:
    got: dict[str, list[tuple[int, bytes]]] = {}
    while time.monotonic() < until:
        try:
            frame = ws.recv(timeout=0.2)
        except TimeoutError:
            continue
        if isinstance(frame, bytes) and frame[0] == 1:
            sub, ns = struct.unpack_from("<IQ", frame, 1)
            got.setdefault(topics[sub], []).append((ns, frame[13:]))
    return got


def test_the_node_topics_reach_a_client_latched_ones_late_subscribers_too() -> None:
    with LiveServer(port=0) as server:
        store = server.typestore
        m = RosMessages(store)
        mirror = LiveMirror(
            server,
            TopicsConfig(odom="/robot/odom"),
            np.array([0.1, 0.0, 0.0]),
            serialize=lambda msg: bytes(store.serialize_cdr(msg, msg.__msgtype__)),
        )
        path = m.path(0.5, np.array([[0.0, 0.0], [1.0, 0.0]]))
        mirror.message("/plan", path, 0.5)  # before anyone listens: latched
        url = f"ws://127.0.0.1:{server.port}"
        with ws_client.connect(url, subprotocols=["foxglove.sdk.v1"], close_timeout=1) as ws:
            topics, types = subscribe_all(ws, len(mirror.types))
            deadline = time.monotonic() + 10
            while not all(server.wants(t) for t in mirror.types) and time.monotonic() < deadline:
                time.sleep(0.02)
            pose = np.array([1.0, 2.0, 0.5])
            odom = m.odometry(1.25, pose, np.array([0.3, 0.1]))
            mirror.message("/robot/odom", odom, 1.25)
            mirror.odometry("odom", pose, 1.25)
            mirror.tick(1.25, "t 1.2 s | navigating")
            got = collect(ws, topics, time.monotonic() + 1.0)
    assert types["/robot/odom"] == "nav_msgs/msg/Odometry"
    ns, data = got["/robot/odom"][0]
    assert ns == 1_250_000_000
    back = store.deserialize_cdr(data, "nav_msgs/msg/Odometry")
    assert (back.pose.pose.position.x, back.pose.pose.position.y) == (1.0, 2.0)
    tf = store.deserialize_cdr(got["/tf"][0][1], "tf2_msgs/msg/TFMessage").transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("odom", "base_link")
    assert tf.transform.translation.y == 2.0
    laser = store.deserialize_cdr(got["/tf_static"][0][1], "tf2_msgs/msg/TFMessage")
    assert laser.transforms[0].transform.translation.x == 0.1
    plan = store.deserialize_cdr(got["/plan"][0][1], "nav_msgs/msg/Path")
    assert len(plan.poses) == 2
    status = store.deserialize_cdr(got[STATUS_TOPIC][0][1], "std_msgs/msg/String")
    assert status.data == "t 1.2 s | navigating"
    assert "/cmd_vel" not in got  # nothing was published on it


def test_ros2_live_options_are_checked_before_ros_starts() -> None:
    pytest.importorskip("rclpy")
    from hinav.cli import app

    result = CliRunner().invoke(app, ["ros2", "--sim-robot", "aisle", "--live"])
    assert result.exit_code == 2
    assert "--live: serves the navigator node's topics: give --params" in result.stderr
    result = CliRunner().invoke(app, ["ros2", "--sim-robot", "aisle", "--live-address", ":0"])
    assert result.exit_code == 2 and "--live-address: applies with --live only" in result.stderr
