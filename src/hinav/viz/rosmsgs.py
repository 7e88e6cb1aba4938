"""ROS 2 messages of an episode, built once for the bag and the live stream.

:class:`RosMessages` builds ``rosbags`` message objects (ROS 2 Jazzy definitions) from
hinav's arrays; :func:`static_markers`, :func:`moving_markers` and :func:`people_markers`
draw the world as ``visualization_msgs/MarkerArray`` markers. ``hinav run --bag`` /
``hinav export`` (:mod:`hinav.viz.bag`) write them into an MCAP file, ``hinav run --live``
(:mod:`hinav.viz.live`) streams them to Foxglove; both CDR-serialise them with the
typestore's ``serialize_cdr`` and describe them with its ``ros2msg`` definitions.

Frames (REP 105): ``map`` -> ``odom`` -> ``base_link`` -> ``laser``; hinav's pose is
ground truth, so ``map`` -> ``odom`` is the identity.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.lidar import Scan
from hinav.core.path import Path
from hinav.scenario.spec import Scenario

MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
LASER_FRAME = "laser"

LATCHED_TOPICS = frozenset({"/tf_static", "/plan", "/goal_pose", "/map", "/obstacles"})
"""Topics published once per episode (offered ``transient_local``, as a map server is)."""


def nanoseconds(t: float) -> int:
    """A time ``t`` [s] in whole nanoseconds (message stamps, log times)."""
    return round(t * 1e9)


class RosMessages:
    """Builds rosbags message objects of one typestore."""

    def __init__(self, typestore: Any) -> None:
        self.store = typestore
        self.T = typestore.types

    def stamp(self, t: float) -> Any:
        ns = nanoseconds(t)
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
        text: str = "",
        delete: bool = False,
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
            "action": DELETE if delete else ADD,
            "pose": self.pose(*pose),
            "scale": self.vec3(*scale),
            "color": T["std_msgs/msg/ColorRGBA"](r=color[0], g=color[1], b=color[2], a=color[3]),
            "lifetime": T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            "frame_locked": frame_locked,
            "points": pts,
            "colors": [],
            "text": text,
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


ADD = 0
DELETE = 2
"""Marker actions."""
SPHERE = 2
CYLINDER = 3
LINE_STRIP = 4
SPHERE_LIST = 7
TEXT_VIEW_FACING = 9


def _closed(points: FloatArray) -> FloatArray:
    pts = np.asarray(points, dtype=float)
    return np.vstack([pts, pts[:1]])


def static_markers(m: RosMessages, scenario: Scenario) -> list[Any]:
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


def moving_markers(m: RosMessages, scenario: Scenario, t: float) -> list[Any]:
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


def people_markers(
    m: RosMessages, scenario: Scenario, t: float, positions: FloatArray
) -> list[Any]:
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


def navigation_markers(
    m: RosMessages,
    t: float,
    candidates: FloatArray | None,
    subgoal: FloatArray | None,
    status: str,
) -> list[Any]:
    """The planner's view at time ``t`` [s]: the sub-goal candidates ``(K, 2)`` [m] of its
    last replan (grey), the sub-goal chosen ``(2,)`` [m] (green) and ``status`` as text
    floating over the robot (``base_link``); a part that is ``None`` is deleted."""
    out: list[Any] = []
    grey = (0.6, 0.6, 0.6, 0.8)
    if candidates is not None and len(candidates):
        out.append(
            m.marker(
                t, "subgoal_candidates", 0, SPHERE_LIST, points=candidates,
                scale=(0.08, 0.08, 0.08), color=grey,
            )
        )  # fmt: skip
    else:
        out.append(m.marker(t, "subgoal_candidates", 0, SPHERE_LIST, delete=True))
    if subgoal is not None:
        out.append(
            m.marker(
                t, "subgoal", 0, SPHERE, pose=(float(subgoal[0]), float(subgoal[1]), 0.0),
                scale=(0.2, 0.2, 0.2), color=(0.1, 0.8, 0.2, 1.0),
            )
        )  # fmt: skip
    else:
        out.append(m.marker(t, "subgoal", 0, SPHERE, delete=True))
    out.append(
        m.marker(
            t, "status", 0, TEXT_VIEW_FACING, frame=BASE_FRAME, pose=(0.0, 0.0, 1.0),
            scale=(0.0, 0.0, 0.25), color=(1.0, 1.0, 1.0, 1.0), frame_locked=True, text=status,
        )
    )  # fmt: skip
    return out


# ============================================================================ topics


def latched_messages(
    m: RosMessages, scenario: Scenario, global_path: Path, t0: float
) -> list[tuple[str, Any]]:
    """``(topic, message)`` of the :data:`LATCHED_TOPICS` at time ``t0`` [s]: the laser's
    mount, the global path, the goal, the map (if the world has a grid), the obstacles."""
    lidar_offset = np.asarray(scenario.lidar.offset, dtype=float)
    tf_type = m.store.types["tf2_msgs/msg/TFMessage"]
    out: list[tuple[str, Any]] = [
        (
            "/tf_static",
            tf_type(transforms=[m.transform(t0, BASE_FRAME, LASER_FRAME, lidar_offset)]),
        ),
        ("/plan", m.path(t0, global_path.points)),
    ]
    goal = np.asarray(scenario.goal, dtype=float)
    goal_yaw = float(goal[2]) if len(goal) > 2 else 0.0
    out.append(
        (
            "/goal_pose",
            m.store.types["geometry_msgs/msg/PoseStamped"](
                header=m.header(t0, MAP_FRAME), pose=m.pose(goal[0], goal[1], goal_yaw)
            ),
        )
    )
    if scenario.world.grid is not None:
        out.append(("/map", m.occupancy_grid(t0, scenario.world.grid)))
    out.append(("/obstacles", m.marker_array(static_markers(m, scenario))))
    return out


def cycle_messages(
    m: RosMessages,
    scenario: Scenario,
    t: float,
    pose: FloatArray,
    velocity: FloatArray,
    command: FloatArray,
    scan: Scan,
    people: FloatArray | None,
) -> list[tuple[str, Any]]:
    """``(topic, message)`` of one control cycle at time ``t`` [s].

    Args:
        m: The message builder.
        scenario: The episode's scenario (moving obstacles, people's sizes).
        t: The cycle's simulation time [s].
        pose: ``(3,)`` the robot's true pose (x [m], y [m], yaw [rad]).
        velocity: ``(2,)`` (v [m/s], omega [rad/s]).
        command: ``(2,)`` the command sent (v [m/s], omega [rad/s]).
        scan: The cycle's lidar scan.
        people: ``(N, 2)`` the people's positions [m], or ``None`` without people.

    Returns:
        ``/tf``, ``/odom``, ``/scan``, ``/cmd_vel``, and ``/moving_obstacles`` and
        ``/people`` where the world has them.
    """
    tf_type = m.store.types["tf2_msgs/msg/TFMessage"]
    period = float(scenario.spec.sim.control_period)
    transforms = [
        m.transform(t, MAP_FRAME, ODOM_FRAME, np.zeros(3)),
        m.transform(t, ODOM_FRAME, BASE_FRAME, pose),
    ]
    out: list[tuple[str, Any]] = [
        ("/tf", tf_type(transforms=transforms)),
        ("/odom", m.odometry(t, pose, velocity)),
        ("/scan", m.laser_scan(t, scan, period)),
        ("/cmd_vel", m.twist(command)),
    ]
    if scenario.world.moving:
        out.append(("/moving_obstacles", m.marker_array(moving_markers(m, scenario, t))))
    if people is not None:
        out.append(("/people", m.marker_array(people_markers(m, scenario, t, people))))
    return out


__all__ = [
    "BASE_FRAME",
    "CYLINDER",
    "LASER_FRAME",
    "LATCHED_TOPICS",
    "LINE_STRIP",
    "MAP_FRAME",
    "ODOM_FRAME",
    "RosMessages",
    "cycle_messages",
    "latched_messages",
    "moving_markers",
    "nanoseconds",
    "navigation_markers",
    "people_markers",
    "static_markers",
]
