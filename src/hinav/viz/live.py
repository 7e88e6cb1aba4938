"""An episode streamed to Foxglove as it runs (``hinav run --live``).

:class:`LiveStream` is an episode observer (:mod:`hinav.sim.observe`) that serves the
Foxglove WebSocket protocol with the Foxglove SDK (``foxglove-sdk``, the ``live`` extra)
on the loopback by default (``ws://127.0.0.1:8765``, Foxglove's default connection). It
sends the bag's topics with the bag's messages (:mod:`hinav.viz.rosmsgs`: ROS 2 message
definitions as ``ros2msg`` schemas, CDR-encoded), stamped with simulation time:

* every control cycle: ``/tf``, ``/odom``, ``/scan``, ``/cmd_vel``, and
  ``/moving_obstacles`` and ``/people`` where the world has them, as in the bag
  (:mod:`hinav.viz.bag`);
* at the start, and again to each client that subscribes later: ``/tf_static``,
  ``/plan``, ``/goal_pose``, ``/map`` (a world with a grid) and ``/obstacles``;
* ``/local_plan`` (``nav_msgs/msg/Path``) for each new local path, ``/mpc_prediction``
  (``nav_msgs/msg/Path``) every cycle the tracker predicts;
* every cycle, what the bag does not have: ``/nav_markers``
  (``visualization_msgs/msg/MarkerArray``: the sub-goal candidates of the last replan,
  the sub-goal, the status as text over the robot) and ``/nav_status``
  (``std_msgs/msg/String``: time, mode, planner state, the MPC's horizons Np and Nc,
  speed).

The stream never holds the episode up: the SDK queues each client's messages and drops
the oldest for a client that reads too slowly, and a topic no client subscribes to is not
even converted, so a slow or absent viewer leaves the episode (and its log) unchanged.
Pacing to real time is :class:`~hinav.sim.observe.RealTimePacer`'s, a separate observer.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.path import Path
from hinav.errors import InputError
from hinav.scenario.spec import Scenario
from hinav.sim.observe import CycleFrame
from hinav.viz.rosmsgs import (
    LATCHED_TOPICS,
    RosMessages,
    cycle_messages,
    latched_messages,
    nanoseconds,
    navigation_markers,
)

if TYPE_CHECKING:  # the SDK is an optional extra, imported when a stream starts
    from foxglove.websocket import ChannelView, Client, ServerListener

DEFAULT_HOST = "127.0.0.1"
"""The loopback: only this machine's Foxglove sees the stream unless asked otherwise."""
DEFAULT_PORT = 8765
"""Foxglove's default WebSocket port."""
ADDRESS_OPTION = "--live-address"
SUBSCRIBE_SETTLE = 0.3
"""[s] waited after a viewer's first subscription (its panels subscribe one by one)."""

TOPIC_TYPES: dict[str, str] = {
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/plan": "nav_msgs/msg/Path",
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/obstacles": "visualization_msgs/msg/MarkerArray",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/odom": "nav_msgs/msg/Odometry",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/moving_obstacles": "visualization_msgs/msg/MarkerArray",
    "/people": "visualization_msgs/msg/MarkerArray",
    "/local_plan": "nav_msgs/msg/Path",
    "/mpc_prediction": "nav_msgs/msg/Path",
    "/nav_markers": "visualization_msgs/msg/MarkerArray",
    "/nav_status": "std_msgs/msg/String",
}
"""Every topic the stream may send and its ROS 2 message type."""


def parse_address(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (``[::1]:PORT`` for IPv6; ``:PORT`` on the loopback) -> ``(host, port)``.

    Raises:
        InputError: Not of that form, or the port not in 0 .. 65535 (0: any free port).
    """
    host, sep, port_text = text.strip().rpartition(":")
    if not sep or not port_text.isdigit():
        raise InputError(
            f"must be HOST:PORT, e.g. 127.0.0.1:8765, not {text!r}", field=ADDRESS_OPTION
        )
    port = int(port_text)
    if port > 65535:
        raise InputError(f"port must be 0 .. 65535, not {port}", field=ADDRESS_OPTION)
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    return (host or DEFAULT_HOST), port


@dataclass
class LiveSummary:
    """What a :class:`LiveStream` sent.

    Attributes:
        url: The WebSocket address served (``ws://host:port``).
        cycles: Control cycles shown.
        counts: Topic -> messages sent to at least one subscriber.
        publish_ms: Wall-clock time [ms] spent converting and handing over, per cycle.
    """

    url: str
    cycles: int = 0
    counts: dict[str, int] = field(default_factory=dict)
    publish_ms: list[float] = field(default_factory=list)

    @property
    def publish_ms_mean(self) -> float:
        """Mean time per cycle [ms] (0 before the first cycle)."""
        return float(np.mean(self.publish_ms)) if self.publish_ms else 0.0


class _Subscriptions:
    """Who subscribed to what, as the server's callbacks (on its thread) report it."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.count = 0
        self._new: set[str] = set()

    def subscribed(self, topic: str) -> None:
        with self._lock:
            self.count += 1
            self._new.add(topic)

    def unsubscribed(self) -> None:
        with self._lock:
            self.count = max(self.count - 1, 0)

    def take_new(self) -> set[str]:
        """The topics subscribed to since the last call."""
        with self._lock:
            new, self._new = self._new, set()
        return new


def _listener(subscriptions: _Subscriptions) -> ServerListener:
    """A Foxglove server listener that reports to ``subscriptions``."""
    from foxglove.websocket import ServerListener

    class Listener(ServerListener):
        def on_subscribe(self, client: Client, channel: ChannelView) -> None:
            subscriptions.subscribed(str(channel.topic))

        def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
            subscriptions.unsubscribed()

    return Listener()


class LiveStream:
    """Serves an episode to Foxglove while it runs (an episode observer).

    Args:
        host: The address to listen on (default: the loopback).
        port: The TCP port (0: any free one; see :attr:`port`).
        wait_for_viewer: At the episode's start wait up to this long [s] for a client to
            subscribe (0: start at once).
        name: The server's name shown in Foxglove.

    Raises:
        InputError: The server cannot listen there (port in use, unknown host), on the
            ``--live-address`` option.
    """

    wants_trace = True  # the sub-goal candidates and the planner state are in the trace

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        *,
        wait_for_viewer: float = 0.0,
        name: str = "hinav",
    ) -> None:
        import foxglove
        from foxglove.websocket import Capability
        from rosbags.typesys import Stores, get_typestore

        self._foxglove = foxglove
        self._context = foxglove.Context()
        self._subscriptions = _Subscriptions()
        try:
            self._server = foxglove.start_server(
                name=name,
                host=host,
                port=port,
                capabilities=[Capability.Time],
                server_listener=_listener(self._subscriptions),
                context=self._context,
            )
        except RuntimeError as exc:
            reason = str(exc).removeprefix("FoxgloveError: ")
            raise InputError(
                f"cannot serve on {host}:{port}: {reason}", field=ADDRESS_OPTION
            ) from exc
        self.wait_for_viewer = float(wait_for_viewer)
        url_host = f"[{host}]" if ":" in host else host
        self.summary = LiveSummary(url=f"ws://{url_host}:{self._server.port}")
        self._msgs = RosMessages(get_typestore(Stores.ROS2_JAZZY))
        self._channels: dict[str, Any] = {}
        self._latched: dict[str, tuple[bytes, int]] = {}  # topic -> (CDR, log time [ns])
        self._scenario: Scenario | None = None
        self._nav_view: tuple[Any, Any] = (None, None)  # (candidates, sub-goal) shown
        for topic, msgtype in TOPIC_TYPES.items():
            self._channel(topic, msgtype)

    @property
    def port(self) -> int:
        """The TCP port served."""
        return int(self._server.port)

    # ------------------------------------------------------------------ observer
    def on_start(self, scenario: Scenario, global_path: Path) -> None:
        self._scenario = scenario
        self._nav_view = (None, None)
        t0 = 0.0
        self._latched = {}
        self._subscriptions.take_new()  # subscribed already: the first sending reaches them
        for topic, msg in latched_messages(self._msgs, scenario, global_path, t0):
            self._latched[topic] = (self._encode(msg), nanoseconds(t0))
            self._send_latched(topic)
        deadline = time.monotonic() + self.wait_for_viewer
        while self._subscriptions.count == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        if self.wait_for_viewer > 0 and self._subscriptions.count:
            time.sleep(SUBSCRIBE_SETTLE)
        self._resend_latched()

    def on_cycle(self, frame: CycleFrame) -> None:
        if self._scenario is None:
            raise RuntimeError("on_cycle before on_start")
        start = time.perf_counter()
        self._resend_latched()
        m = self._msgs
        t = frame.time
        row = frame.row
        ns = nanoseconds(t)
        self._server.broadcast_time(ns)
        pose = np.array([row["x"], row["y"], row["yaw"]], dtype=float)
        velocity = np.array([row["v"], row["omega"]], dtype=float)
        command = np.asarray(frame.cycle.command, dtype=float)
        people = _people(row)
        wanted = {topic for topic, ch in self._channels.items() if ch.has_sinks()}
        if wanted & {"/tf", "/odom", "/scan", "/cmd_vel", "/moving_obstacles", "/people"}:
            scan = frame.observation.scan
            for topic, msg in cycle_messages(
                m, self._scenario, t, pose, velocity, command, scan, people
            ):
                self._log(topic, msg, ns, wanted)
        ref = frame.cycle.reference
        if frame.new_local_path and "/local_plan" in wanted:
            self._log("/local_plan", m.path(t, ref.path.points), ns, wanted)
        prediction = frame.cycle.tracker.prediction
        if prediction is not None and "/mpc_prediction" in wanted:
            self._log("/mpc_prediction", m.path(t, prediction), ns, wanted)
        status = status_text(frame)
        if "/nav_status" in wanted:
            string = m.store.types["std_msgs/msg/String"](data=status)
            self._log("/nav_status", string, ns, wanted)
        if "/nav_markers" in wanted:
            candidates, subgoal = self._planner_view(frame)
            markers = navigation_markers(m, t, candidates, subgoal, status)
            self._log("/nav_markers", m.marker_array(markers), ns, wanted)
        self.summary.cycles += 1
        self.summary.publish_ms.append(1e3 * (time.perf_counter() - start))

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Stop serving (the clients are disconnected)."""
        self._server.stop()

    def __enter__(self) -> LiveStream:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # ------------------------------------------------------------------ helpers
    def _channel(self, topic: str, msgtype: str) -> None:
        definition, _ = self._msgs.store.generate_msgdef(msgtype, ros_version=2)
        schema = self._foxglove.Schema(
            name=msgtype, encoding="ros2msg", data=definition.encode("utf-8")
        )
        self._channels[topic] = self._foxglove.Channel(
            topic, schema=schema, message_encoding="cdr", context=self._context
        )

    def _encode(self, msg: Any) -> bytes:
        return bytes(self._msgs.store.serialize_cdr(msg, msg.__msgtype__))

    def _log(self, topic: str, msg: Any, ns: int, wanted: set[str]) -> None:
        if topic in wanted:
            self._channels[topic].log(self._encode(msg), log_time=ns)
            self.summary.counts[topic] = self.summary.counts.get(topic, 0) + 1

    def _send_latched(self, topic: str) -> None:
        data, ns = self._latched[topic]
        channel = self._channels[topic]
        if channel.has_sinks():
            channel.log(data, log_time=ns)
            self.summary.counts[topic] = self.summary.counts.get(topic, 0) + 1

    def _resend_latched(self) -> None:
        """The once-per-episode topics again, to whoever subscribed to them since."""
        for topic in self._subscriptions.take_new() & LATCHED_TOPICS:
            if topic in self._latched:
                self._send_latched(topic)

    def _planner_view(self, frame: CycleFrame) -> tuple[FloatArray | None, FloatArray | None]:
        """The sub-goal candidates of the last replan ``(K, 2)`` [m] and the sub-goal
        ``(2,)`` [m] (kept from cycle to cycle: the trace has them when they change)."""
        trace = frame.cycle.plan.trace or {}
        candidates, subgoal = self._nav_view
        replan = trace.get("replan")
        if isinstance(replan, dict) and replan.get("candidates") is not None:
            candidates = np.asarray(replan["candidates"], dtype=float).reshape(-1, 2)
        if "subgoal" in trace:
            sg = trace["subgoal"]
            subgoal = None if sg is None else np.asarray(sg, dtype=float)[:2]
        self._nav_view = (candidates, subgoal)
        return candidates, subgoal


def status_text(frame: CycleFrame) -> str:
    """One line of the cycle's state: time [s], mode, planner state, MPC horizons."""
    cycle = frame.cycle
    parts = [f"t {frame.time:.1f} s", f"mode {cycle.mode}"]
    state = cycle.info.get("planner_state")
    if state is not None:
        parts.append(f"state {state}")
    info = cycle.tracker.info
    if "np" in info:
        parts.append(f"Np {info['np']} Nc {info.get('nc', 0)}")
    parts.append(f"v {float(frame.row['v']):.2f} m/s")
    return " | ".join(parts)


def _people(row: Any) -> FloatArray | None:
    """The people's positions ``(N, 2)`` [m] in a log row (``person<i>_x``, ``person<i>_y``,
    as :func:`hinav.sim.crowd.logged_positions` reads a log), or ``None`` without people."""
    n = 0
    while f"person{n}_x" in row:
        n += 1
    if n == 0:
        return None
    return np.array([[row[f"person{i}_x"], row[f"person{i}_y"]] for i in range(n)], dtype=float)


__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "TOPIC_TYPES",
    "LiveStream",
    "LiveSummary",
    "parse_address",
    "status_text",
]
