"""The ROS 2 node logic without ROS: the navigator and the simulated robot over a fake bus.

The fake transport delivers every message one control tick late, as the two ROS nodes'
timers do, so this is the loop ``test_ros2_loopback.py`` runs over DDS, in-process.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hinav.errors import InputError
from hinav.ros2.config import Ros2NodeConfig, load_node_config
from hinav.ros2.core import (
    NavigatorCore,
    SimRobotCore,
    quaternion_from_yaw,
    yaw_from_quaternion,
)
from hinav.scenario.spec import load_scenario

HERE = Path(__file__).parent


def drive(core: NavigatorCore, robot: SimRobotCore, send: str, max_ticks: int = 600) -> int:
    """Run both over a bus with one tick of delay; returns the ticks used."""
    period = robot.scenario.spec.sim.control_period
    wall = 0.0
    pending_cmd = None
    for tick in range(max_ticks):
        obs = robot.obs
        scan = obs.scan
        core.on_odom(obs.time, obs.pose, obs.velocity, wall)
        core.on_scan(
            obs.time,
            scan.ranges,
            float(scan.angles[0]),
            float(scan.angles[1] - scan.angles[0]),
            scan.range_min,
            scan.range_max,
            wall,
        )
        if tick % 10 == 0:  # the robot offers its path (or goal) once a second
            if send == "path":
                core.on_path(robot.global_path.points)
            else:
                core.on_goal(np.array([*robot.scenario.goal[:2], 0.0]))
        if pending_cmd is not None:
            robot.on_cmd(pending_cmd, wall)
        result = core.tick(wall)
        pending_cmd = result.command
        robot.tick(wall)
        wall += period
        if robot.done:
            return tick
    return max_ticks


@pytest.mark.parametrize("send", ["path", "goal"])
def test_navigator_core_drives_the_sim_robot_to_the_goal(send: str) -> None:
    config, base = load_node_config(HERE / "params.yaml")
    core = NavigatorCore(config, base)
    robot = SimRobotCore(load_scenario(HERE / "small.yaml"), seed=0)
    ticks = drive(core, robot, send)
    assert robot.status == "succeeded", robot.result()
    assert ticks < 300
    # the navigator saw the goal too and stops
    obs = robot.obs
    core.on_odom(obs.time, obs.pose, obs.velocity, 1e6)
    core.on_scan(
        obs.time,
        obs.scan.ranges,
        float(obs.scan.angles[0]),
        float(obs.scan.angles[1] - obs.scan.angles[0]),
        0.05,
        4.0,
        1e6,
    )
    out = core.tick(1e6)
    assert out.status == "succeeded" and np.all(out.command == 0)
    # the same path offered again does not restart the episode
    core.on_path(robot.global_path.points)
    assert core.tick(1e6).status == "succeeded"


def test_waits_stops_when_stale_and_reports_bad_goals() -> None:
    core = NavigatorCore(Ros2NodeConfig(scenario=str(HERE / "small.yaml")))
    assert core.tick(0.0).status == "waiting"
    robot = SimRobotCore(load_scenario(HERE / "small.yaml"), seed=0)
    obs = robot.obs
    core.on_odom(obs.time, obs.pose, obs.velocity, 0.0)
    core.on_scan(0.0, obs.scan.ranges, -math.pi, 2 * math.pi / 180, 0.05, 4.0, 0.0)
    assert core.tick(0.0).status == "idle"
    core.on_path(np.array([[0.0, 0.0], [3.0, 0.0]]))
    out = core.tick(0.05)
    assert out.status == "navigating" and out.command[0] >= 0.0
    assert out.prediction is not None and out.prediction.shape[1] == 3
    stale = core.tick(5.0)  # no odometry for 5 s
    assert stale.status == "stale" and np.all(stale.command == 0)
    core.on_path(np.zeros((0, 2)))
    assert core.tick(5.0).status == "idle"


def test_params_file_errors_name_the_field(tmp_path: Path) -> None:
    p = tmp_path / "p.yaml"
    p.write_text("hinav:\n  ros__parameters:\n    control_rate: -1.0\n")
    with pytest.raises(InputError, match=r"hinav\.control_rate"):
        load_node_config(p)
    p.write_text("control_rate: 10.0\nplanner: {name: no-such-planner}\n")
    config, base = load_node_config(p)
    with pytest.raises(InputError, match="no-such-planner"):
        NavigatorCore(config, base)
    p.write_text("topics: {odometry: /odom}\n")
    with pytest.raises(InputError, match=r"topics\.odometry: unknown key"):
        load_node_config(p)


@pytest.mark.parametrize(
    ("body", "field", "reason"),
    [
        ("control_rate: 0.0", "hinav.control_rate", "greater than 0"),
        ("control_rate: 1.0e+9", "hinav.control_rate", "less than or equal to 1000"),
        ("scan_timeout: 1.0e+9", "hinav.scan_timeout", "less than or equal to 3600"),
        ("topics: {odom: 'bad topic'}", "hinav.topics.odom", "not a valid ROS 2 topic name"),
        ("topics: {cmd_vel: /a//b}", "hinav.topics.cmd_vel", "not a valid ROS 2 topic name"),
        ("topics: {scan: /scan/}", "hinav.topics.scan", "not a valid ROS 2 topic name"),
        ("topics: {path: /9plan}", "hinav.topics.path", "not a valid ROS 2 topic name"),
        ("bogus: 1", "hinav.bogus", "unknown key"),
        ("planner: {name: nope}", "planner.name", "unknown planner 'nope'"),
        ("map: nowhere.yaml", None, "cannot read the map YAML"),
    ],
)
def test_node_params_are_checked_at_start_up_and_name_the_file(
    tmp_path: Path, body: str, field: str | None, reason: str
) -> None:
    """Every mistake is an InputError before the node spins (``hinav validate`` uses it)."""
    (tmp_path / "small.yaml").write_text((HERE / "small.yaml").read_text())
    p = tmp_path / "params.yaml"
    p.write_text(f"hinav:\n  ros__parameters:\n    scenario: small.yaml\n    {body}\n")
    with pytest.raises(InputError) as err:
        config, base = load_node_config(p)
        NavigatorCore(config, base, p)
    assert err.value.field == field
    assert reason in err.value.reason
    assert err.value.source is not None
    assert err.value.source.endswith("params.yaml" if field else "nowhere.yaml")


@pytest.mark.parametrize("name", ["/odom", "odom", "~/odom", "/robot_1/scan", "/a/b_c/d9"])
def test_valid_topic_names_pass(name: str) -> None:
    assert Ros2NodeConfig.model_validate({"topics": {"odom": name}}).topics.odom == name


def test_quaternions() -> None:
    for yaw in (-3.0, -1.0, 0.0, 0.5, 3.1):
        assert yaw_from_quaternion(*quaternion_from_yaw(yaw)) == pytest.approx(yaw)


def test_message_conversions() -> None:
    pytest.importorskip("rclpy")
    from nav_msgs.msg import Odometry
    from nav_msgs.msg import Path as PathMsg

    from hinav.ros2.node import fill_path, odom_to_arrays, path_to_points

    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 500_000_000
    msg.pose.pose.position.x, msg.pose.pose.position.y = 1.0, 2.0
    _, _, msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = quaternion_from_yaw(0.7)
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = 0.3, -0.2
    t, pose, vel = odom_to_arrays(msg)
    assert t == 12.5
    np.testing.assert_allclose(pose, [1.0, 2.0, 0.7])
    np.testing.assert_allclose(vel, [0.3, -0.2])
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    path = fill_path(PathMsg(), pts, "odom", 3.0)
    assert path.header.frame_id == "odom" and path.header.stamp.sec == 3
    np.testing.assert_allclose(path_to_points(path), pts)
    assert len(fill_path(PathMsg(), None, "odom", 3.0).poses) == 0
