"""`hinav run --live`: a Foxglove WebSocket client on the loopback sees the episode.

The client is the ``websockets`` package speaking the Foxglove WebSocket protocol
(``foxglove.sdk.v1``): JSON ``advertise``, ``subscribe``; binary ``messageData`` frames
(op 1, subscription id u32, log time u64 [ns], CDR payload), decoded with rosbags' codec.
"""

from __future__ import annotations

import json
import socket
import struct
import subprocess
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("foxglove")
pytest.importorskip("rosbags")
ws_client = pytest.importorskip("websockets.sync.client")

from rosbags.typesys import Stores, get_typestore  # noqa: E402

from hinav.cli import app  # noqa: E402
from hinav.scenario.spec import load_scenario  # noqa: E402
from hinav.sim.episode import run_episode  # noqa: E402
from hinav.sim.log import EpisodeLog  # noqa: E402
from hinav.sim.observe import RealTimePacer  # noqa: E402
from hinav.viz.bag import replay_scans  # noqa: E402
from hinav.viz.live import TOPIC_TYPES, LiveStream  # noqa: E402
from hinav.viz.live_server import parse_address  # noqa: E402

SCENE = """
name: live-small
robot: {radius: 0.15, max_speed: 0.5}
start: [0.0, 0.0, 0.0]
goal: [2.5, 0.0]
global_path: {points: [[0, 0], [2.5, 0]]}
world:
  bounds: [-1, -2, 4, 2]
  obstacles:
    - box: {center: [1.3, 0.05], size: [0.3, 0.3]}
sensor: {lidar: {range: 4.0, beams: 90, noise_std: 0.01}}
sim: {max_time: 30.0}
"""

STORE = get_typestore(Stores.ROS2_JAZZY)


@dataclass
class Received:
    """What the client got: the advertised channels by topic, and per topic the
    ``(log time [ns], CDR payload)`` of each message."""

    channels: dict[str, dict[str, Any]] = field(default_factory=dict)
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)

    def decoded(self, topic: str) -> list[tuple[int, Any]]:
        msgtype = self.channels[topic]["schemaName"]
        return [(ns, STORE.deserialize_cdr(data, msgtype)) for ns, data in self.messages[topic]]


def watch(
    port: int,
    subscribed: threading.Event,
    out: Received,
    *,
    stall_until: threading.Event | None = None,
) -> None:
    """Connect, subscribe to every advertised topic, collect until the server closes
    (with ``stall_until``: subscribe, then read nothing until it is set, a stalled viewer)."""
    url = f"ws://127.0.0.1:{port}"
    with ws_client.connect(url, subprotocols=["foxglove.sdk.v1"], close_timeout=1) as ws:
        while len(out.channels) < len(TOPIC_TYPES):
            msg = json.loads(ws.recv(timeout=10))
            if msg["op"] == "advertise":
                out.channels.update({c["topic"]: c for c in msg["channels"]})
        topics = sorted(out.channels)
        subs = [{"id": i, "channelId": out.channels[t]["id"]} for i, t in enumerate(topics)]
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        subscribed.set()
        if stall_until is not None:
            stall_until.wait(timeout=60)
            return
        while True:
            try:
                frame = ws.recv(timeout=30)
            except Exception:  # the server stopped at the episode's end
                return
            if isinstance(frame, bytes) and frame[0] == 1:
                sub, ns = struct.unpack_from("<IQ", frame, 1)
                out.messages.setdefault(topics[sub], []).append((ns, frame[13:]))


def scene(tmp_path: Path) -> Path:
    path = tmp_path / "live.yaml"
    path.write_text(SCENE)
    return path


def test_a_client_receives_odom_and_scan_that_decode_to_the_episode(tmp_path: Path) -> None:
    out_dir = tmp_path / "out"
    cmd = [sys.executable, "-m", "hinav.cli", "run", str(scene(tmp_path)), "--out", str(out_dir)]
    cmd += ["--no-plot", "--live", "--live-address", "127.0.0.1:0", "--live-wait", "60"]
    cmd += ["--speed", "25"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()
        assert line.startswith("live: serving ws://127.0.0.1:"), line
        port = int(line.split("ws://127.0.0.1:")[1].split()[0])
        got = Received()
        watch(port, threading.Event(), got)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "cycles streamed" in err
    for topic in ("/odom", "/scan"):
        ch = got.channels[topic]
        assert (ch["encoding"], ch["schemaEncoding"]) == ("cdr", "ros2msg")
        assert ch["schemaName"] == TOPIC_TYPES[topic]
        assert ch["schema"].startswith("std_msgs/Header header")  # the full ros2msg definition
    log = EpisodeLog.load(out_dir / "log.npz")
    cols = log.columns
    t_ns = np.round(cols["t"] * 1e9).astype(np.int64)
    # every cycle's odometry, stamped with simulation time, at the logged true pose
    odom = got.decoded("/odom")
    assert [ns for ns, _ in odom] == t_ns.tolist()
    xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m in odom])
    np.testing.assert_array_equal(xy, np.stack([cols["x"], cols["y"]], axis=-1))
    q = np.array([[m.pose.pose.orientation.z, m.pose.pose.orientation.w] for _, m in odom])
    yaw = 2.0 * np.arctan2(q[:, 0], q[:, 1])
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - cols["yaw"]))), 0.0, atol=1e-9)
    np.testing.assert_array_equal([m.twist.twist.linear.x for _, m in odom], cols["v"])
    # every cycle's scan: the ranges the simulator gave the stack (replayed bit for bit)
    scan = got.decoded("/scan")
    assert [ns for ns, _ in scan] == t_ns.tolist()
    scans, source = replay_scans(load_scenario(str(scene(tmp_path))), cols, log.meta["seed"])
    assert source == "replayed"
    for (_, m), expected in zip(scan, scans, strict=True):
        np.testing.assert_array_equal(m.ranges, expected.ranges.astype(np.float32))
        assert m.header.frame_id == "laser"
    # the once-per-episode topics and the planner's view came too
    assert len(got.messages["/plan"]) >= 1
    status = got.decoded("/nav_status")
    assert len(status) == len(t_ns) and "mode " in status[0][1].data


def test_the_log_is_the_same_with_and_without_live(tmp_path: Path) -> None:
    scn = load_scenario(str(scene(tmp_path)))
    plain = run_episode(scn)
    with LiveStream(port=0, wait_for_viewer=30) as live:
        stalled = Received()
        subscribed = threading.Event()
        done = threading.Event()
        viewer = threading.Thread(
            target=watch, args=(live.port, subscribed, stalled), kwargs={"stall_until": done}
        )
        viewer.start()
        try:
            watched = run_episode(scn, observers=[RealTimePacer(200.0), live])
        finally:
            done.set()
            viewer.join(timeout=10)
        assert subscribed.is_set() and live.summary.counts["/scan"] == live.summary.cycles
    assert set(watched.log.columns) == set(plain.log.columns)
    for name, col in plain.log.columns.items():
        np.testing.assert_array_equal(watched.log.columns[name], col, err_msg=name)
    assert watched.log.meta == plain.log.meta
    assert watched.trace is None  # the planner traced for the stream, the episode kept none
    assert live.summary.cycles == len(plain.log.columns["t"])


def test_the_pacer_holds_simulation_time_to_wall_time() -> None:
    now = [100.0]
    slept: list[float] = []

    def sleep(dt: float) -> None:
        slept.append(dt)
        now[0] += dt

    pacer = RealTimePacer(2.0, clock=lambda: now[0], sleep=sleep)

    @dataclass
    class Frame:
        time: float

    for t in (0.0, 1.0, 2.0):
        pacer.on_cycle(Frame(t))  # type: ignore[arg-type]
    assert slept == pytest.approx([0.5, 0.5])  # 2 s simulated at 2x real time: 1 s of wall
    now[0] += 10.0  # a stall: no burst to catch up, pacing goes on from here
    pacer.on_cycle(Frame(3.0))  # type: ignore[arg-type]
    pacer.on_cycle(Frame(4.0))  # type: ignore[arg-type]
    assert slept[2:] == pytest.approx([0.5])
    with pytest.raises(ValueError, match="speed"):
        RealTimePacer(0.0)


def test_addresses_parse_and_bad_ones_name_the_option() -> None:
    assert parse_address("127.0.0.1:8765") == ("127.0.0.1", 8765)
    assert parse_address("[::1]:0") == ("::1", 0)
    assert parse_address(":9000") == ("127.0.0.1", 9000)
    for bad in ("localhost", "1.2.3.4:port", "1.2.3.4:70000"):
        with pytest.raises(Exception, match="--live-address"):
            parse_address(bad)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--live-address", "nowhere"], "--live-address: must be HOST:PORT"),
        (["--live-address", "no-such-host.invalid:0"], "--live-address: cannot serve on"),
        (["--live-address", "in-use"], "Address already in use"),
    ],
)
def test_a_bad_address_exits_2_with_one_line(tmp_path: Path, args: list[str], message: str) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        args = [a.replace("in-use", f"127.0.0.1:{taken.getsockname()[1]}") for a in args]
        result = CliRunner().invoke(app, ["run", "--live", *args, "--out", str(tmp_path)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr


def test_live_options_need_live_and_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    result = CliRunner().invoke(app, ["run", "--speed", "2", "--out", str(tmp_path)])
    assert result.exit_code == 2 and "--speed: applies with --live only" in result.stderr
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "foxglove" else find_spec(name),
    )
    result = CliRunner().invoke(app, ["run", "--live", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "hinav: error: --live: needs the 'live' extra: pip install 'hinav[live]'"
    )


def test_importing_hinav_does_not_import_the_sdk() -> None:
    code = "import sys, hinav.cli, hinav.viz.live; print('foxglove' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
