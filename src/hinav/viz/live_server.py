"""A Foxglove WebSocket server for ROS 2 messages (the ``live`` extra: ``foxglove-sdk``).

:class:`LiveServer` wraps the Foxglove SDK's server for what ``hinav run --live`` and
``hinav ros2 --live`` need: one channel per topic with the message's ROS 2 definition
as its ``ros2msg`` schema (from ``rosbags``' typestore, the definitions the bag stores)
and CDR-encoded messages; latched topics, kept and sent again to each client that
subscribes later (as ``transient_local`` does in ROS); and the cost of a message paid
only when some client subscribes to its topic (:meth:`LiveServer.wants`).

Sending never waits for a client: the SDK queues each client's messages and drops the
oldest for one that reads too slowly. The server listens on the loopback unless given
another address.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from hinav.errors import InputError

if TYPE_CHECKING:  # the SDK is an optional extra, imported when a server starts
    from foxglove.websocket import ChannelView, Client, ServerListener

DEFAULT_HOST = "127.0.0.1"
"""The loopback: only this machine's Foxglove sees the stream unless asked otherwise."""
DEFAULT_PORT = 8765
"""Foxglove's default WebSocket port."""
ADDRESS_OPTION = "--live-address"
TIME_BROADCAST_PERIOD = 0.1
"""[s] of wall clock between the server's time broadcasts (one costs about 0.5 ms)."""
SUBSCRIBE_SETTLE = 0.3
"""[s] waited after a viewer's first subscription (its panels subscribe one by one)."""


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
    """What a :class:`LiveServer` sent.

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


class LiveServer:
    """A Foxglove WebSocket server of CDR-encoded ROS 2 messages.

    Args:
        host: The address to listen on (default: the loopback).
        port: The TCP port (0: any free one; see :attr:`port`).
        name: The server's name shown in Foxglove.

    Raises:
        InputError: The server cannot listen there (port in use, unknown host), on the
            ``--live-address`` option.
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *, name: str = "hinav"):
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
            where = f"{host}:{port}"
            raise InputError(f"cannot serve on {where}: {reason}", field=ADDRESS_OPTION) from exc
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        url_host = f"[{host}]" if ":" in host else host
        self.summary = LiveSummary(url=f"ws://{url_host}:{self._server.port}")
        self._channels: dict[str, Any] = {}
        self._latched: dict[str, tuple[bytes, int]] = {}  # topic -> (CDR, log time [ns])
        self._last_broadcast = -math.inf  # wall clock [s] of the last time broadcast

    @property
    def port(self) -> int:
        """The TCP port served."""
        return int(self._server.port)

    def advertise(self, topic: str, msgtype: str) -> None:
        """Offer ``topic`` with ROS 2 message type ``msgtype`` (``nav_msgs/msg/Path``)."""
        if topic in self._channels:
            return
        definition, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        schema = self._foxglove.Schema(
            name=msgtype, encoding="ros2msg", data=definition.encode("utf-8")
        )
        self._channels[topic] = self._foxglove.Channel(
            topic, schema=schema, message_encoding="cdr", context=self._context
        )

    def wants(self, topic: str) -> bool:
        """Some client subscribes to ``topic`` (else there is no need to build its message)."""
        channel = self._channels.get(topic)
        return channel is not None and bool(channel.has_sinks())

    def send(self, topic: str, data: bytes, ns: int) -> None:
        """Send a CDR-encoded message on an advertised ``topic``, logged at ``ns`` [ns]."""
        if self.wants(topic):
            self._channels[topic].log(data, log_time=ns)
            self.summary.counts[topic] = self.summary.counts.get(topic, 0) + 1

    def encode(self, msg: Any) -> bytes:
        """A ``rosbags`` message object in CDR."""
        return bytes(self.typestore.serialize_cdr(msg, msg.__msgtype__))

    def latch(self, topic: str, data: bytes, ns: int) -> None:
        """Send ``data`` on ``topic`` now and to every client that subscribes later."""
        self._latched[topic] = (data, ns)
        self.send(topic, data, ns)

    def refresh(self) -> None:
        """The latched topics again, to whoever subscribed to them since the last call."""
        for topic in self._subscriptions.take_new():
            if topic in self._latched:
                self.send(topic, *self._latched[topic])

    def forget_subscriptions(self) -> None:
        """Clients subscribed so far need no resending (the next latch reaches them)."""
        self._subscriptions.take_new()

    def broadcast_time(self, ns: int) -> None:
        """Tell the clients the current time [ns] (at most every
        :data:`TIME_BROADCAST_PERIOD` of wall clock): Foxglove's clock follows it."""
        now = time.perf_counter()
        if now - self._last_broadcast >= TIME_BROADCAST_PERIOD:
            self._server.broadcast_time(ns)
            self._last_broadcast = now

    def wait_for_viewer(self, timeout: float) -> bool:
        """Wait up to ``timeout`` [s] for a client to subscribe; whether one did."""
        deadline = time.monotonic() + timeout
        while self._subscriptions.count == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        if self._subscriptions.count == 0:
            return False
        if timeout > 0:
            time.sleep(SUBSCRIBE_SETTLE)
        return True

    def close(self) -> None:
        """Stop serving (the clients are disconnected)."""
        self._server.stop()

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "LiveServer",
    "LiveSummary",
    "parse_address",
]
