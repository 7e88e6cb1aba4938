"""ROS 2 bags (MCAP): written by `hinav run --bag` / `hinav export`, read back independently.

The files are read with the ``mcap`` package's reader (not rosbags, which wrote them) and
the messages deserialised with rosbags' CDR codec against the schemas stored in the file.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("rosbags")
mcap_reader = pytest.importorskip("mcap.reader")

from rosbags.typesys import Stores, get_typestore  # noqa: E402

from hinav.cli import app  # noqa: E402
from hinav.scenario.spec import load_scenario  # noqa: E402
from hinav.sim.log import EpisodeLog  # noqa: E402
from hinav.sim.simulator import Simulator  # noqa: E402

SCENARIO = """
name: bag-room
robot: {radius: 0.15, max_speed: 0.4}
start: [0.5, 1.0, 0.0]
goal: [4.5, 1.0]
global_path: {points: [[0.5, 1.0], [4.5, 1.0]]}
world:
  map: room.yaml
  map_known: true
  obstacles:
    - box: {center: [2.5, 1.05], size: [0.3, 0.3]}
    - moving: {name: person, circle: {radius: 0.2}, waypoints: [[3.8, 0.2], [3.8, 0.4]],
               speed: 0.1}
sensor: {lidar: {range: 4.0, beams: 90, noise_std: 0.01}}
sim: {max_time: 40.0}
"""

PER_CYCLE = ("/odom", "/cmd_vel", "/scan", "/tf", "/moving_obstacles")
ONCE = ("/plan", "/goal_pose", "/map", "/obstacles", "/tf_static")


def write_room(d: Path) -> Path:
    """A 5 m x 2 m room (walls one cell thick) as a map_server map, and the scenario."""
    h, w = 40, 100
    img = np.full((h, w), 254, dtype=np.uint8)
    img[0, :] = img[-1, :] = img[:, 0] = img[:, -1] = 0
    (d / "room.pgm").write_bytes(f"P5\n{w} {h}\n255\n".encode() + img.tobytes())
    (d / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    p = d / "room-scenario.yaml"
    p.write_text(SCENARIO)
    return p


def _de(ts: Any, data: bytes, msgtype: str) -> Any:
    """A message deserialised with rosbags' CDR codec."""
    return ts.deserialize_cdr(data, msgtype)


def read_bag(path: Path) -> tuple[dict[str, list[tuple[int, bytes]]], dict[str, str], Any]:
    """Topic -> [(log_time ns, data)], topic -> message type, and the summary."""
    out: dict[str, list[tuple[int, bytes]]] = {}
    types: dict[str, str] = {}
    with path.open("rb") as fh:
        reader = mcap_reader.make_reader(fh)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert schema is not None and schema.encoding == "ros2msg"
            assert channel.message_encoding == "cdr"
            out.setdefault(channel.topic, []).append((message.log_time, message.data))
            types[channel.topic] = schema.name
    return out, types, summary


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("bag")
    scn = write_room(d)
    res = CliRunner().invoke(
        app,
        ["run", str(scn), "--out", str(d / "out"), "--trace", "--bag", str(d / "run.mcap"),
         "--no-plot", "--quiet"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    return d


def test_run_bag_topics_counts_and_timestamps(run_dir: Path) -> None:
    log = EpisodeLog.load(run_dir / "out" / "log.npz")
    n = len(log)
    msgs, types, summary = read_bag(run_dir / "run.mcap")
    assert set(msgs) == {*PER_CYCLE, *ONCE, "/local_plan", "/mpc_prediction"}
    for topic in PER_CYCLE:
        assert len(msgs[topic]) == n, topic
    trace = json.loads((run_dir / "out" / "trace.json").read_text())
    assert len(msgs["/mpc_prediction"]) == sum(1 for e in trace if e.get("prediction"))
    for topic in ONCE:
        assert len(msgs[topic]) == 1, topic
    assert 1 <= len(msgs["/local_plan"]) <= int(log["ref_version"].max()) + 1
    assert types["/odom"] == "nav_msgs/msg/Odometry"
    assert types["/scan"] == "sensor_msgs/msg/LaserScan"
    assert types["/tf"] == "tf2_msgs/msg/TFMessage"
    assert types["/map"] == "nav_msgs/msg/OccupancyGrid"
    assert types["/obstacles"] == "visualization_msgs/msg/MarkerArray"
    expected = [round(t * 1e9) for t in log["t"]]
    assert [ts for ts, _ in msgs["/odom"]] == expected
    assert [ts for ts, _ in msgs["/scan"]] == expected
    # rosbag2's own metadata record and the offered QoS make it a rosbag2 MCAP file
    assert summary is not None
    names = [m.name for m in summary.metadata_indexes]
    assert names == ["rosbag2"]
    qos = {c.topic: c.metadata.get("offered_qos_profiles", "") for c in summary.channels.values()}
    assert "durability: 1" in qos["/map"] or "transient_local" in qos["/map"]


def test_message_contents(run_dir: Path) -> None:
    ts = get_typestore(Stores.ROS2_JAZZY)
    log = EpisodeLog.load(run_dir / "out" / "log.npz")
    msgs, _, _ = read_bag(run_dir / "run.mcap")
    k = len(log) // 2
    odom = _de(ts, msgs["/odom"][k][1], "nav_msgs/msg/Odometry")
    assert odom.header.frame_id == "odom" and odom.child_frame_id == "base_link"
    assert odom.header.stamp.sec + 1e-9 * odom.header.stamp.nanosec == pytest.approx(log["t"][k])
    assert odom.pose.pose.position.x == log["x"][k] and odom.pose.pose.position.y == log["y"][k]
    q = odom.pose.pose.orientation
    assert 2.0 * math.atan2(q.z, q.w) == pytest.approx(log["yaw"][k], abs=1e-12)
    assert odom.twist.twist.linear.x == log["v"][k]
    cmd = _de(ts, msgs["/cmd_vel"][k][1], "geometry_msgs/msg/Twist")
    assert (cmd.linear.x, cmd.angular.z) == (log["cmd_v"][k], log["cmd_omega"][k])
    tf = _de(ts, msgs["/tf"][k][1], "tf2_msgs/msg/TFMessage")
    chain = [(t.header.frame_id, t.child_frame_id) for t in tf.transforms]
    assert chain == [("map", "odom"), ("odom", "base_link")]
    assert tf.transforms[1].transform.translation.x == log["x"][k]
    # the first scan is the simulator's first scan, noise and all (replayed exactly)
    scn = load_scenario(run_dir / "room-scenario.yaml")
    obs, _ = Simulator(scn).reset(seed=int(log.meta["seed"]))
    scan = _de(ts, msgs["/scan"][0][1], "sensor_msgs/msg/LaserScan")
    assert scan.header.frame_id == "laser" and len(scan.ranges) == 90
    np.testing.assert_array_equal(scan.ranges, obs.scan.ranges.astype(np.float32))
    assert scan.angle_min == pytest.approx(obs.scan.angles[0])
    assert scan.range_max == pytest.approx(4.0)
    grid = _de(ts, msgs["/map"][0][1], "nav_msgs/msg/OccupancyGrid")
    assert (grid.info.width, grid.info.height) == (100, 40)
    assert grid.info.resolution == pytest.approx(0.05)
    cells = np.asarray(grid.data).reshape(40, 100)
    assert cells[0, 50] == 100 and cells[20, 50] == 0  # row 0 is the bottom wall
    plan = _de(ts, msgs["/plan"][0][1], "nav_msgs/msg/Path")
    assert plan.poses[0].pose.position.x == pytest.approx(0.5)
    assert plan.poses[-1].pose.position.x == pytest.approx(4.5)
    markers = _de(ts, msgs["/obstacles"][0][1], "visualization_msgs/msg/MarkerArray")
    assert {m.ns for m in markers.markers} == {"polygons", "footprint"}
    people = _de(ts, msgs["/moving_obstacles"][k][1], "visualization_msgs/msg/MarkerArray")
    assert people.markers[0].ns == "person"
    assert people.markers[0].pose.position.x == pytest.approx(3.8)
    trace = json.loads((run_dir / "out" / "trace.json").read_text())
    with_pred = [e for e in trace if e.get("prediction")]
    j = len(with_pred) // 2
    pred = _de(ts, msgs["/mpc_prediction"][j][1], "nav_msgs/msg/Path")
    assert msgs["/mpc_prediction"][j][0] == round(with_pred[j]["t"] * 1e9)
    assert len(pred.poses) == len(with_pred[j]["prediction"])
    assert pred.poses[1].pose.position.x == pytest.approx(with_pred[j]["prediction"][1][0])


def test_export_reproduces_the_run_bag(run_dir: Path) -> None:
    res = CliRunner().invoke(
        app, ["export", str(run_dir / "out"), "--bag", str(run_dir / "export.mcap")]
    )
    assert res.exit_code == 0, res.output
    assert "reproduced exactly" in res.output
    ran, _, _ = read_bag(run_dir / "run.mcap")
    exported, _, _ = read_bag(run_dir / "export.mcap")
    assert set(exported) == set(ran)
    for topic in ("/odom", "/scan", "/cmd_vel", "/tf", "/map", "/plan", "/mpc_prediction"):
        assert exported[topic] == ran[topic], topic


def test_export_recasts_or_refuses_when_the_scenario_changed(tmp_path: Path) -> None:
    scn = write_room(tmp_path)
    runner = CliRunner()
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(scn), "--out", str(out), "--no-plot", "--quiet"])
    assert res.exit_code == 0, res.output
    # the box moved since the run: the replay no longer matches, scans are re-cast
    scn.write_text(SCENARIO.replace("center: [2.5, 1.05]", "center: [2.5, 1.5]"))
    res = runner.invoke(app, ["export", str(out), "--bag", str(tmp_path / "a.mcap")])
    assert res.exit_code == 0, res.output
    assert "re-cast noise-free" in res.output
    assert "/mpc_prediction: needs the trace" in res.output
    msgs, _, _ = read_bag(tmp_path / "a.mcap")
    assert len(msgs["/scan"]) == len(EpisodeLog.load(out / "log.npz"))
    # the scenario is gone: one line, exit 2
    scn.unlink()
    res = runner.invoke(app, ["export", str(out), "--bag", str(tmp_path / "b.mcap")])
    assert res.exit_code == 2
    assert "cannot re-load the scenario" in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "b.mcap").exists()
    res = runner.invoke(app, ["export", str(tmp_path), "--bag", str(tmp_path / "c.mcap")])
    assert res.exit_code == 2 and "no log.npz" in res.output.replace("\n", "")


def test_people_are_markers_where_the_log_has_them(tmp_path: Path) -> None:
    scn_path = write_room(tmp_path)
    scn_path.write_text(
        SCENARIO.replace("sim: {max_time: 40.0}", "sim: {max_time: 3.0}").replace(
            "sensor:", "  people:\n    - {goals: [[4.0, 1.6], [1.0, 1.6]], speed: 0.8}\nsensor:"
        )
    )
    res = CliRunner().invoke(
        app,
        ["run", str(scn_path), "--out", str(tmp_path / "out"), "--bag",
         str(tmp_path / "run.mcap"), "--no-plot", "--quiet"],
    )  # fmt: skip
    assert res.exit_code in (0, 1), res.output  # a 3 s episode does not reach the goal
    log = EpisodeLog.load(tmp_path / "out" / "log.npz")
    msgs, types, _ = read_bag(tmp_path / "run.mcap")
    assert types["/people"] == "visualization_msgs/msg/MarkerArray"
    assert len(msgs["/people"]) == len(log)
    ts = get_typestore(Stores.ROS2_JAZZY)
    k = len(log) - 1
    arr = _de(ts, msgs["/people"][k][1], "visualization_msgs/msg/MarkerArray")
    (marker,) = arr.markers
    assert marker.ns == "person0"
    assert marker.pose.position.x == pytest.approx(log["person0_x"][k])
    assert marker.pose.position.y == pytest.approx(log["person0_y"][k])
    assert marker.scale.x == pytest.approx(0.5)  # the default radius, 0.25 m
    walked = math.hypot(log["person0_x"][k] - 4.0, log["person0_y"][k] - 1.6)
    assert walked > 0.5
