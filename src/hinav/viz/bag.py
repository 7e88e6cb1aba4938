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

import math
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

MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
LASER_FRAME = "laser"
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


# ============================================================================ messages


def _ns(t: float) -> int:
    return round(t * 1e9)


class _Msgs:
    """Builds rosbags message objects of one typestore."""

    def __init__(self, typestore: Any) -> None:
        self.store = typestore
        self.T = typestore.types

    def stamp(self, t: float) -> Any:
        ns = _ns(t)
        return self.T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)

    def header(self, t: float, frame: str) -> Any:
        return self.T["std_msgs/msg/Header"](stamp=self.stamp(t), frame_id=frame)

    def vec3(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
        return self.T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def quat(self, yaw: float) -> Any:
        return self.T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw)
        )

    def pose(self, x: float, y: float, yaw: float) -> Any:
        point = self.T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)
        return self.T["geometry_msgs/msg/Pose"](position=point, orientation=self.quat(float(yaw)))

    def path(self, t: float, points: FloatArray, frame: str = MAP_FRAME) -> Any:
        pts = np.asarray(points, dtype=float)
        if pts.shape[1] >= 3:
            yaw = pts[:, 2]
        elif len(pts) > 1:
            d = np.diff(pts[:, :2], axis=0)
            yaw = np.append(np.arctan2(d[:, 1], d[:, 0]), np.arctan2(d[-1, 1], d[-1, 0]))
        else:
            yaw = np.zeros(len(pts))
        stamped = self.T["geometry_msgs/msg/PoseStamped"]
        poses = [
            stamped(header=self.header(t, frame), pose=self.pose(p[0], p[1], a))
            for p, a in zip(pts, yaw, strict=True)
        ]
        return self.T["nav_msgs/msg/Path"](header=self.header(t, frame), poses=poses)

    def transform(self, t: float, parent: str, child: str, pose: FloatArray) -> Any:
        tf = self.T["geometry_msgs/msg/Transform"](
            translation=self.vec3(pose[0], pose[1]), rotation=self.quat(float(pose[2]))
        )
        return self.T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t, parent), child_frame_id=child, transform=tf
        )

    def odometry(self, t: float, pose: FloatArray, velocity: FloatArray) -> Any:
        cov = np.zeros(36)
        pwc = self.T["geometry_msgs/msg/PoseWithCovariance"](pose=self.pose(*pose), covariance=cov)
        twist = self.twist(velocity)
        twc = self.T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=cov.copy())
        return self.T["nav_msgs/msg/Odometry"](
            header=self.header(t, ODOM_FRAME), child_frame_id=BASE_FRAME, pose=pwc, twist=twc
        )

    def twist(self, command: FloatArray) -> Any:
        return self.T["geometry_msgs/msg/Twist"](
            linear=self.vec3(command[0]), angular=self.vec3(z=command[1])
        )

    def laser_scan(self, t: float, scan: Scan, period: float) -> Any:
        a = scan.angles
        inc = float(a[1] - a[0]) if len(a) > 1 else 0.0
        return self.T["sensor_msgs/msg/LaserScan"](
            header=self.header(t, LASER_FRAME),
            angle_min=float(a[0]),
            angle_max=float(a[-1]),
            angle_increment=inc,
            time_increment=0.0,
            scan_time=float(period),
            range_min=float(scan.range_min),
            range_max=float(scan.range_max),
            ranges=np.asarray(scan.ranges, dtype=np.float32),
            intensities=np.zeros(0, dtype=np.float32),
        )

    def occupancy_grid(self, t: float, grid: Any) -> Any:
        h, w = grid.shape
        info = self.T["nav_msgs/msg/MapMetaData"](
            map_load_time=self.stamp(t),
            resolution=float(grid.resolution),
            width=int(w),
            height=int(h),
            origin=self.pose(grid.origin[0], grid.origin[1], 0.0),
        )
        data = np.asarray(grid.data)
        cells = np.where(data < 0, -1, np.clip(data, 0, 100)).astype(np.int8).ravel()
        return self.T["nav_msgs/msg/OccupancyGrid"](
            header=self.header(t, MAP_FRAME), info=info, data=cells
        )

    def marker(
        self,
        t: float,
        ns: str,
        ident: int,
        kind: int,
        *,
        frame: str = MAP_FRAME,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        scale: tuple[float, float, float] = (1.0, 1.0, 1.0),
        color: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 1.0),
        points: FloatArray | None = None,
        frame_locked: bool = False,
    ) -> Any:
        T = self.T
        pts = []
        if points is not None:
            point = T["geometry_msgs/msg/Point"]
            pts = [point(x=float(p[0]), y=float(p[1]), z=0.0) for p in points]
        fields: dict[str, Any] = {
            "header": self.header(t, frame),
            "ns": ns,
            "id": ident,
            "type": kind,
            "action": 0,
            "pose": self.pose(*pose),
            "scale": self.vec3(*scale),
            "color": T["std_msgs/msg/ColorRGBA"](r=color[0], g=color[1], b=color[2], a=color[3]),
            "lifetime": T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            "frame_locked": frame_locked,
            "points": pts,
            "colors": [],
            "text": "",
            "mesh_resource": "",
            "mesh_use_embedded_materials": False,
        }
        marker_type = T["visualization_msgs/msg/Marker"]
        names = set(marker_type.__dataclass_fields__)
        if "texture" in names:  # Iron and newer
            fields["texture_resource"] = ""
            fields["texture"] = T["sensor_msgs/msg/CompressedImage"](
                header=self.header(t, frame), format="", data=np.zeros(0, dtype=np.uint8)
            )
            fields["uv_coordinates"] = []
            fields["mesh_file"] = T["visualization_msgs/msg/MeshFile"](
                filename="", data=np.zeros(0, dtype=np.uint8)
            )
        return marker_type(**{k: v for k, v in fields.items() if k in names})

    def marker_array(self, markers: list[Any]) -> Any:
        return self.T["visualization_msgs/msg/MarkerArray"](markers=markers)


CYLINDER = 3
LINE_STRIP = 4


def _closed(points: FloatArray) -> FloatArray:
    pts = np.asarray(points, dtype=float)
    return np.vstack([pts, pts[:1]])


def _static_markers(m: _Msgs, scenario: Scenario) -> list[Any]:
    world = scenario.world
    out: list[Any] = []
    grey = (0.35, 0.35, 0.35, 1.0)
    for i, c in enumerate(world.circles):
        d = 2.0 * c.radius
        out.append(
            m.marker(
                0.0, "circles", i, CYLINDER, pose=(*c.center, 0.0), scale=(d, d, 0.5), color=grey
            )
        )
    for i, p in enumerate(world.polygons):
        out.append(
            m.marker(
                0.0,
                "polygons",
                i,
                LINE_STRIP,
                points=_closed(p.points),
                scale=(0.05, 0, 0),
                color=grey,
            )
        )
    fp = scenario.robot.footprint
    blue = (0.1, 0.4, 0.9, 1.0)
    if fp.radius is not None:
        ang = np.linspace(0.0, 2.0 * np.pi, 33)
        outline = fp.radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    else:
        outline = _closed(np.asarray(fp.polygon))
    out.append(
        m.marker(
            0.0,
            "footprint",
            0,
            LINE_STRIP,
            frame=BASE_FRAME,
            points=outline,
            scale=(0.03, 0, 0),
            color=blue,
            frame_locked=True,
        )
    )
    return out


def _moving_markers(m: _Msgs, scenario: Scenario, t: float) -> list[Any]:
    out: list[Any] = []
    orange = (1.0, 0.55, 0.1, 1.0)
    for i, ob in enumerate(scenario.world.moving):
        pos = ob.position_at(t)
        if ob.radius is not None:
            d = 2.0 * ob.radius
            out.append(
                m.marker(
                    t,
                    ob.name,
                    i,
                    CYLINDER,
                    pose=(pos[0], pos[1], 0.0),
                    scale=(d, d, 1.7),
                    color=orange,
                )
            )
        elif ob.polygon is not None:
            out.append(
                m.marker(
                    t,
                    ob.name,
                    i,
                    LINE_STRIP,
                    points=_closed(ob.polygon + pos),
                    scale=(0.05, 0, 0),
                    color=orange,
                )
            )
    return out


def _people_markers(m: _Msgs, scenario: Scenario, t: float, positions: FloatArray) -> list[Any]:
    """One cylinder per person at ``positions`` ``(N, 2)`` [m] (a person is 1.7 m tall)."""
    pink = (0.9, 0.4, 0.7, 1.0)
    out: list[Any] = []
    for i, (person, pos) in enumerate(zip(scenario.spec.world.people, positions, strict=False)):
        d = 2.0 * person.radius
        out.append(
            m.marker(
                t,
                person.name or f"person{i}",
                i,
                CYLINDER,
                pose=(float(pos[0]), float(pos[1]), 0.0),
                scale=(d, d, 1.7),
                color=pink,
            )
        )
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
    period = float(scenario.spec.sim.control_period)
    m = _Msgs(get_typestore(Stores.ROS2_JAZZY))
    counts: dict[str, int] = {}
    notes: list[str] = []
    messages: list[tuple[int, int, str, Any]] = []  # (ns, order, topic, message)

    def put(topic: str, time: float, msg: Any) -> None:
        messages.append((_ns(time), len(messages), topic, msg))

    t0 = float(t[0]) if n else 0.0
    identity = np.zeros(3)
    lidar_offset = np.asarray(scenario.lidar.offset, dtype=float)
    put(
        "/tf_static",
        t0,
        m.store.types["tf2_msgs/msg/TFMessage"](
            transforms=[m.transform(t0, BASE_FRAME, LASER_FRAME, lidar_offset)]
        ),
    )
    put("/plan", t0, m.path(t0, global_path.points))
    goal = np.asarray(scenario.goal, dtype=float)
    goal_yaw = float(goal[2]) if len(goal) > 2 else 0.0
    put(
        "/goal_pose",
        t0,
        m.store.types["geometry_msgs/msg/PoseStamped"](
            header=m.header(t0, MAP_FRAME), pose=m.pose(goal[0], goal[1], goal_yaw)
        ),
    )
    if scenario.world.grid is not None:
        put("/map", t0, m.occupancy_grid(t0, scenario.world.grid))
    else:
        notes.append("/map: the world has no occupancy grid")
    put("/obstacles", t0, m.marker_array(_static_markers(m, scenario)))
    tf_type = m.store.types["tf2_msgs/msg/TFMessage"]
    for i in range(n):
        ti = float(t[i])
        put(
            "/tf",
            ti,
            tf_type(
                transforms=[
                    m.transform(ti, MAP_FRAME, ODOM_FRAME, identity),
                    m.transform(ti, ODOM_FRAME, BASE_FRAME, poses[i]),
                ]
            ),
        )
        put("/odom", ti, m.odometry(ti, poses[i], vel[i]))
        put("/scan", ti, m.laser_scan(ti, scans[i], period))
        put("/cmd_vel", ti, m.twist(cmd[i]))
        if scenario.world.moving:
            put("/moving_obstacles", ti, m.marker_array(_moving_markers(m, scenario, ti)))
        if people is not None:
            put("/people", ti, m.marker_array(_people_markers(m, scenario, ti, people[i])))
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

    latched = {"/tf_static", "/plan", "/goal_pose", "/map", "/obstacles"}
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
                        offered_qos_profiles=_qos(topic in latched),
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
