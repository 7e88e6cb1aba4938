"""Parameters of ``hinav ros2``: one YAML file, validated like a scenario.

The file is either a plain mapping or a ROS 2 params file (``<node>: ros__parameters:
{...}``; the first node with ``ros__parameters`` is read). Keys::

    scenario: aisle            # optional: robot, sensor offset, planner and controller
                               # defaults from this scenario (a file or a built-in name)
    robot: {radius: 0.22, max_speed: 0.26, max_yaw_rate: 1.0}   # scenario schema
    planner: {name: improved-dwa}
    controller: {name: adaptive-mpc}
    control_rate: 10.0         # [Hz]
    goal_tolerance: 0.2        # [m]
    map: maps/room.yaml        # optional map_server map to plan on when a goal pose arrives
    laser_offset: [0.0, 0.0, 0.0]   # base_link -> laser (x [m], y [m], yaw [rad])
    topics: {odom: /odom, scan: /scan, path: /plan, goal: /goal_pose, cmd_vel: /cmd_vel,
             local_path: /local_plan, prediction: /mpc_prediction}

Relative paths (``scenario``, ``map``) are relative to the params file.
"""

from __future__ import annotations

import re
from pathlib import Path as FsPath
from typing import Annotated, Any

from pydantic import AfterValidator, Field

from hinav.config import Config, NonNegFloat, Pose2, PosFloat, Str, validate
from hinav.errors import InputError
from hinav.io.yamlio import excerpt, read_yaml

ROS_PARAMS = "ros__parameters"
NODE_NAME = "hinav"
"""The node name whose ``ros__parameters`` a params file gives hinav."""
MAX_CONTROL_RATE = 1000.0
"""[Hz] Fastest control loop accepted."""
MAX_TIMEOUT = 3600.0
"""[s] Longest staleness timeout accepted."""

_TOPIC = re.compile(r"^(~/|/)?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")


def _topic_name(name: str) -> str:
    """A ROS 2 topic name: ``/``-separated tokens of letters, digits and ``_``, each not
    starting with a digit; optionally absolute (``/``) or private (``~/``); no ``//``, no
    trailing ``/`` (the rules of ROS 2's topic and service names)."""
    if not _TOPIC.match(name) or "__" in name:
        raise ValueError(f"not a valid ROS 2 topic name: {excerpt(name)}")
    return name


Topic = Annotated[Str, AfterValidator(_topic_name)]


class TopicsConfig(Config):
    """Topic names."""

    odom: Topic = Field("/odom", description="nav_msgs/Odometry in (the robot's pose).")
    scan: Topic = Field("/scan", description="sensor_msgs/LaserScan in.")
    path: Topic = Field("/plan", description="nav_msgs/Path in: the global path to follow.")
    goal: Topic = Field("/goal_pose", description="geometry_msgs/PoseStamped in: a goal.")
    cmd_vel: Topic = Field("/cmd_vel", description="geometry_msgs/Twist out.")
    local_path: Topic = Field("/local_plan", description="nav_msgs/Path out: the DWA's path.")
    prediction: Topic = Field("/mpc_prediction", description="nav_msgs/Path out: MPC poses.")


class Ros2NodeConfig(Config):
    """``hinav ros2 --params FILE``."""

    scenario: Str | None = Field(
        None, description="Scenario whose robot, planner and controller are the defaults."
    )
    robot: dict[str, Any] | None = Field(None, description="Robot section (scenario schema).")
    planner: dict[str, Any] | None = Field(None, description="Planner section (name + params).")
    controller: dict[str, Any] | None = Field(None, description="Controller section.")
    control_rate: PosFloat = Field(
        10.0, le=MAX_CONTROL_RATE, description="Rate of the control loop [Hz] (at most 1000)."
    )
    goal_tolerance: PosFloat = Field(
        0.2, le=100.0, description="Goal reached within this distance [m]."
    )
    map: Str | None = Field(None, description="map_server map to plan on for a goal pose.")
    laser_offset: Pose2 = Field(
        (0.0, 0.0, 0.0), description="Pose of the laser in base_link (x [m], y [m], yaw [rad])."
    )
    odom_timeout: PosFloat = Field(
        0.5,
        le=MAX_TIMEOUT,
        description="Stop when no odometry arrived for this long (wall clock) [s].",
    )
    scan_timeout: PosFloat = Field(
        1.0, le=MAX_TIMEOUT, description="Stop when no scan arrived for this long (wall clock) [s]."
    )
    min_replan_distance: NonNegFloat = Field(
        0.0, description="Ignore a new global path whose end moved less than this [m]."
    )
    topics: TopicsConfig = Field(default_factory=TopicsConfig)


_NODE_ONLY_KEYS = frozenset(
    {"control_rate", "topics", "laser_offset", "odom_timeout", "scan_timeout",
     "min_replan_distance"}
)  # fmt: skip


def is_node_params(data: Any) -> bool:
    """Whether parsed YAML is a params file of ``hinav ros2``: a ``hinav`` node with
    ``ros__parameters``, or a node (or a plain mapping) that sets keys only hinav's node has
    (``control_rate``, ``topics``, ...)."""
    if not isinstance(data, dict):
        return False
    node = data.get(NODE_NAME)
    if isinstance(node, dict) and isinstance(node.get(ROS_PARAMS), dict):
        return True
    for section in data.values():
        if isinstance(section, dict) and isinstance(section.get(ROS_PARAMS), dict):
            return bool(_NODE_ONLY_KEYS & set(section[ROS_PARAMS]))
    return bool(_NODE_ONLY_KEYS & set(data)) and not {"start", "image"} & set(data)


def load_node_config(path: str | FsPath) -> tuple[Ros2NodeConfig, FsPath]:
    """Read ``hinav ros2``'s params file.

    Returns:
        ``(config, base)``: the validated parameters and the directory relative paths
        are resolved against.
    """
    p = FsPath(path)
    data = read_yaml(p)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError("a params file must be a YAML mapping", source=p)
    prefix = ""
    nodes = [
        n for n, v in data.items() if isinstance(v, dict) and isinstance(v.get(ROS_PARAMS), dict)
    ]
    if nodes:  # a shared launch file: hinav's own node, else the wildcard, else the only one
        node = next((n for n in (NODE_NAME, "/**") if n in nodes), nodes[0])
        data = data[node][ROS_PARAMS]
        prefix = f"{node}"
    config = validate(Ros2NodeConfig, data, source=p, prefix=prefix)
    return config, p.parent


__all__ = ["Ros2NodeConfig", "TopicsConfig", "load_node_config"]
