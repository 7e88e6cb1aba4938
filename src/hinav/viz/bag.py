"""Episodes as ROS 2 bags in MCAP, for Foxglove and ``ros2 bag play``.

The bag is one self-contained ``.mcap`` file written by the ``rosbags`` library (pure
Python) with the rosbag2 MCAP layout: CDR-serialised messages, the message definitions as
``ros2msg`` schemas, the offered QoS per channel and rosbag2's own metadata record, so
Foxglove opens it and ``ros2 bag play FILE.mcap`` replays it. Message definitions are
those of ROS 2 Jazzy (``rosbags``' typestore).

Topics (REP 105 frames: ``map`` -> ``odom`` -> ``base_link`` -> ``laser``; hinav's pose is
ground truth, so ``map`` -> ``odom`` is the identity):

======================  ==================================  ===================================
topic                   type                                when
======================  ==================================  ===================================
``/odom``               ``nav_msgs/msg/Odometry``           every control cycle
``/cmd_vel``            ``geometry_msgs/msg/Twist``         every control cycle
``/scan``               ``sensor_msgs/msg/LaserScan``       every control cycle
``/tf``                 ``tf2_msgs/msg/TFMessage``          every cycle: map->odom->base_link
``/tf_static``          ``tf2_msgs/msg/TFMessage``          once: base_link->laser
``/plan``               ``nav_msgs/msg/Path``               once (the global path)
``/local_plan``         ``nav_msgs/msg/Path``               each new local path
``/mpc_prediction``     ``nav_msgs/msg/Path``               every cycle (with a trace)
``/goal_pose``          ``geometry_msgs/msg/PoseStamped``   once
``/map``                ``nav_msgs/msg/OccupancyGrid``      once, if the world has a map
``/obstacles``          ``visualization_msgs/MarkerArray``  once: static obstacles, footprint
``/moving_obstacles``   ``visualization_msgs/MarkerArray``  every cycle (if any obstacle moves)
``/people``             ``visualization_msgs/MarkerArray``  every cycle (if the log has people)
======================  ==================================  ===================================

Message times are the episode's simulation times (the bag starts at 0 s). Topics written
once are offered ``transient_local``, as a map server or a latched publisher would.

Scans: the log does not store them. :func:`replay_scans` re-runs the simulator with the
logged commands, which reproduces the episode's scans bit for bit (noise included: the
simulator is deterministic for a scenario and seed); it checks every replayed pose and
the footprint's clearance against the log, and when they differ (the scenario file
changed since the run) it re-casts noise-free scans from the logged poses instead, and
says so. The people (``world.people``) are drawn where the log has them (``person<i>_x``,
``person<i>_y``); a re-cast scan does not see them (they are not part of the world file's
geometry but of the simulation), a replayed one does.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.lidar import Lidar, Scan
from hinav.core.path import Path
from hinav.scenario.spec import Scenario
from hinav.sim.crowd import logged_positions
from hinav.viz.rosmsgs import (
    LATCHED_TOPICS,
    RosMessages,
    cycle_messages,
    latched_messages,
    nanoseconds,
)

SCAN_REPLAYED = "replayed"
"""Scans reproduced by re-running the simulator with the logged commands (exact)."""
SCAN_RECAST = "recast"
"""Scans re-cast noise-free from the logged poses (the replay did not match the log)."""


@dataclass
class BagSummary:
    """What :func:`write_bag` wrote.

    Attributes:
        path: The ``.mcap`` file.
        counts: Topic -> number of messages.
        scan_source: :data:`SCAN_REPLAYED`, :data:`SCAN_RECAST` or ``"recorded"``.
        notes: Topics left out and why.
    """

    path: FsPath
    counts: dict[str, int]
    scan_source: str
    notes: list[str] = field(default_factory=list)


# ============================================================================ scans


def replay_scans(
    scenario: Scenario, columns: dict[str, FloatArray], seed: int
) -> tuple[list[Scan], str]:
    """The scan of every logged cycle; see the module docstring.

    Args:
        scenario: The scenario the episode ran.
        columns: The log's columns (``t``, ``x``, ``y``, ``yaw``, ``cmd_v``, ``cmd_omega``).
        seed: The episode's seed.

    Returns:
        ``(scans, source)``: one scan per log row, and :data:`SCAN_REPLAYED` or
        :data:`SCAN_RECAST`.
    """
    from hinav.sim.simulator import Simulator, Status

    t = np.asarray(columns["t"], dtype=float)
    poses = np.stack([columns["x"], columns["y"], columns["yaw"]], axis=-1)
    cmds = np.stack([columns["cmd_v"], columns["cmd_omega"]], axis=-1)
    n = len(t)
    sim = Simulator(scenario)
    obs, _ = sim.reset(seed=seed)
    scans: list[Scan] = []
    clearance = columns.get("clearance")
    for i in range(n):
        if abs(obs.time - t[i]) > 1e-9 or not np.array_equal(obs.pose, poses[i]):
            break
        # the same poses in another world: the footprint's clearance tells
        if clearance is not None and abs(sim.clearance() - float(clearance[i])) > 1e-9:
            break
        scans.append(obs.scan)
        if i + 1 < n:
            if sim.status is not Status.RUNNING:
                break
            obs, *_ = sim.step(cmds[i])
    if len(scans) == n:
        return scans, SCAN_REPLAYED
    return recast_scans(scenario, t, poses), SCAN_RECAST


def recast_scans(scenario: Scenario, times: FloatArray, poses: FloatArray) -> list[Scan]:
    """Noise-free scans ``[(B,)]`` cast from ``poses`` ``(N, 3)`` at ``times`` ``(N,)`` [s]."""
    lidar = Lidar(scenario.lidar.replace(noise_std=0.0, dropout=0.0))
    world = scenario.world
    return [
        lidar.scan(world.snapshot(float(ti)), pose, None, time=float(ti))
        for ti, pose in zip(times, poses, strict=True)
    ]


def local_paths_from_trace(trace: Sequence[dict[str, Any]]) -> list[tuple[float, FloatArray]]:
    """``(time [s], (M, 2) points [m])`` of each local path handed over in a trace."""
    out: list[tuple[float, FloatArray]] = []
    for entry in trace:
        pts = entry.get("local_path")
        if pts:
            arr = np.asarray(pts, dtype=float).reshape(-1, 2)
            if not out or not np.array_equal(out[-1][1], arr):
                out.append((float(entry["t"]), arr))
    return out


# ============================================================================ writing


def _qos(latched: bool) -> list[Any]:
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    zero = QosTime(0, 0)
    return [
        Qos(
            QosHistory.KEEP_LAST,
            1 if latched else 10,
            QosReliability.RELIABLE,
            QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
            zero,
            zero,
            QosLiveliness.AUTOMATIC,
            zero,
            False,
        )
    ]


def write_bag(
    path: str | FsPath,
    scenario: Scenario,
    columns: dict[str, FloatArray],
    *,
    global_path: Path,
    scans: Sequence[Scan],
    scan_source: str,
    local_paths: Iterable[tuple[float, FloatArray]] = (),
    trace: Sequence[dict[str, Any]] | None = None,
) -> BagSummary:
    """Write an episode as a ROS 2 bag in one MCAP file (overwritten if it exists).

    Args:
        path: The ``.mcap`` file to write.
        scenario: The episode's scenario (world, robot, lidar, goal).
        columns: The log's columns (``t``, ``x``, ``y``, ``yaw``, ``v``, ``omega``,
            ``cmd_v``, ``cmd_omega``), ``(N,)`` each.
        global_path: The global path followed.
        scans: ``N`` scans, one per log row (see :func:`replay_scans`).
        scan_source: How the scans were obtained (written into the summary).
        local_paths: ``(time [s], (M, 2) points [m])`` of each new local path.
        trace: The decision trace (adds ``/mpc_prediction``), or ``None``.

    Returns:
        The topics and counts written.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    out = FsPath(path)
    t = np.asarray(columns["t"], dtype=float)
    n = len(t)
    if len(scans) != n:
        raise ValueError(f"need one scan per log row: {len(scans)} scans for {n} rows")
    poses = np.stack([columns["x"], columns["y"], columns["yaw"]], axis=-1)
    vel = np.stack([columns["v"], columns["omega"]], axis=-1)
    cmd = np.stack([columns["cmd_v"], columns["cmd_omega"]], axis=-1)
    people = logged_positions(columns)
    m = RosMessages(get_typestore(Stores.ROS2_JAZZY))
    counts: dict[str, int] = {}
    notes: list[str] = []
    messages: list[tuple[int, int, str, Any]] = []  # (ns, order, topic, message)

    def put(topic: str, time: float, msg: Any) -> None:
        messages.append((nanoseconds(time), len(messages), topic, msg))

    t0 = float(t[0]) if n else 0.0
    for topic, msg in latched_messages(m, scenario, global_path, t0):
        put(topic, t0, msg)
    if scenario.world.grid is None:
        notes.append("/map: the world has no occupancy grid")
    for i in range(n):
        ti = float(t[i])
        persons = None if people is None else people[i]
        for topic, msg in cycle_messages(
            m, scenario, ti, poses[i], vel[i], cmd[i], scans[i], persons
        ):
            put(topic, ti, msg)
    n_local = 0
    for tl, pts in local_paths:
        put("/local_plan", float(tl), m.path(float(tl), pts))
        n_local += 1
    if n_local == 0:
        notes.append("/local_plan: no local path was planned (or no trace to read them from)")
    if trace is not None:
        for entry in trace:
            pred = entry.get("prediction")
            if pred:
                te = float(entry["t"])
                put("/mpc_prediction", te, m.path(te, np.asarray(pred, dtype=float)))
    else:
        notes.append("/mpc_prediction: needs the trace (run with --trace)")
    messages.sort(key=lambda item: (item[0], item[1]))

    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=".hinav-bag-") as tmp:
        bag_dir = FsPath(tmp) / "bag"
        with Writer(bag_dir, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
            conns: dict[str, Any] = {}
            for _, _, topic, msg in messages:
                if topic not in conns:
                    conns[topic] = writer.add_connection(
                        topic,
                        msg.__msgtype__,
                        typestore=m.store,
                        offered_qos_profiles=_qos(topic in LATCHED_TOPICS),
                    )
            for ns, _, topic, msg in messages:
                writer.write(conns[topic], ns, m.store.serialize_cdr(msg, msg.__msgtype__))
                counts[topic] = counts.get(topic, 0) + 1
        os.replace(bag_dir / "bag.mcap", out)
    return BagSummary(path=out, counts=counts, scan_source=scan_source, notes=notes)


__all__ = [
    "SCAN_RECAST",
    "SCAN_REPLAYED",
    "BagSummary",
    "local_paths_from_trace",
    "recast_scans",
    "replay_scans",
    "write_bag",
]
