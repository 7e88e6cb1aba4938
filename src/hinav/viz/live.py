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

The stream never holds the episode up (:class:`~hinav.viz.live_server.LiveServer`: the
SDK drops the oldest messages of a client that reads too slowly, and a topic no client
subscribes to is not even converted), so a slow or absent viewer leaves the episode, and
its log, unchanged. Pacing to real time is :class:`~hinav.sim.observe.RealTimePacer`'s,
a separate observer.
"""

from __future__ import annotations

import time
from types import TracebackType
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.path import Path
from hinav.scenario.spec import Scenario
from hinav.sim.observe import CycleFrame
from hinav.viz.live_server import DEFAULT_HOST, DEFAULT_PORT, LiveServer, LiveSummary
from hinav.viz.rosmsgs import (
    RosMessages,
    cycle_messages,
    latched_messages,
    nanoseconds,
    navigation_markers,
)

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
_PER_CYCLE = frozenset({"/tf", "/odom", "/scan", "/cmd_vel", "/moving_obstacles", "/people"})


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
        self.server = LiveServer(host, port, name=name)
        self.wait_for_viewer = float(wait_for_viewer)
        self._msgs = RosMessages(self.server.typestore)
        self._scenario: Scenario | None = None
        self._nav_view: tuple[Any, Any] = (None, None)  # (candidates, sub-goal) shown
        for topic, msgtype in TOPIC_TYPES.items():
            self.server.advertise(topic, msgtype)

    @property
    def port(self) -> int:
        """The TCP port served."""
        return self.server.port

    @property
    def summary(self) -> LiveSummary:
        """What was sent so far."""
        return self.server.summary

    # ------------------------------------------------------------------ observer
    def on_start(self, scenario: Scenario, global_path: Path) -> None:
        self._scenario = scenario
        self._nav_view = (None, None)
        t0 = 0.0
        self.server.forget_subscriptions()  # subscribed already: the latching reaches them
        for topic, msg in latched_messages(self._msgs, scenario, global_path, t0):
            self.server.latch(topic, self.server.encode(msg), nanoseconds(t0))
        self.server.wait_for_viewer(self.wait_for_viewer)
        self.server.refresh()

    def on_cycle(self, frame: CycleFrame) -> None:
        if self._scenario is None:
            raise RuntimeError("on_cycle before on_start")
        start = time.perf_counter()
        server, m = self.server, self._msgs
        server.refresh()
        t = frame.time
        ns = nanoseconds(t)
        server.broadcast_time(ns)
        row = frame.row
        wanted = {topic for topic in TOPIC_TYPES if server.wants(topic)}

        def send(topic: str, msg: Any) -> None:
            if topic in wanted:
                server.send(topic, server.encode(msg), ns)

        if wanted & _PER_CYCLE:
            pose = np.array([row["x"], row["y"], row["yaw"]], dtype=float)
            velocity = np.array([row["v"], row["omega"]], dtype=float)
            command = np.asarray(frame.cycle.command, dtype=float)
            scan = frame.observation.scan
            for topic, msg in cycle_messages(
                m, self._scenario, t, pose, velocity, command, scan, _people(row)
            ):
                send(topic, msg)
        if frame.new_local_path and "/local_plan" in wanted:
            send("/local_plan", m.path(t, frame.cycle.reference.path.points))
        prediction = frame.cycle.tracker.prediction
        if prediction is not None and "/mpc_prediction" in wanted:
            send("/mpc_prediction", m.path(t, prediction))
        status = status_text(frame)
        if "/nav_status" in wanted:
            send("/nav_status", m.store.types["std_msgs/msg/String"](data=status))
        candidates, subgoal = self._planner_view(frame)
        if "/nav_markers" in wanted:
            markers = navigation_markers(m, t, candidates, subgoal, status)
            send("/nav_markers", m.marker_array(markers))
        self.summary.cycles += 1
        self.summary.publish_ms.append(1e3 * (time.perf_counter() - start))

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Stop serving (the clients are disconnected)."""
        self.server.close()

    def __enter__(self) -> LiveStream:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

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


__all__ = ["TOPIC_TYPES", "LiveStream", "status_text"]
