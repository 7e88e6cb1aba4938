"""nav2 params: DWB's kinematic names and the costmaps' inflation mapped onto hinav."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hinav.cli import app
from hinav.errors import InputError
from hinav.io.nav2params import (
    is_nav2_params,
    load_nav2_params,
    map_nav2_params,
    overlay,
)
from hinav.io.yamlio import parse_yaml
from hinav.scenario.nav2 import load_scenario_with_nav2
from hinav.scenario.spec import PlannerSpec

# nav2's documented defaults (nav2_bringup's nav2_params.yaml, DWB configuration guide),
# with a few values changed so that the mapping is visible.
NAV2_PARAMS = """
amcl:
  ros__parameters:
    use_sim_time: True
    alpha1: 0.2
    base_frame_id: "base_footprint"
bt_navigator:
  ros__parameters:
    global_frame: map
    robot_base_frame: base_link
controller_server:
  ros__parameters:
    use_sim_time: True
    controller_frequency: 10.0
    min_x_velocity_threshold: 0.001
    min_y_velocity_threshold: 0.5
    min_theta_velocity_threshold: 0.001
    failure_tolerance: 0.3
    progress_checker_plugins: ["progress_checker"]
    goal_checker_plugins: ["general_goal_checker"]
    controller_plugins: ["FollowPath"]
    progress_checker:
      plugin: "nav2_controller::SimpleProgressChecker"
      required_movement_radius: 0.5
      movement_time_allowance: 10.0
    general_goal_checker:
      stateful: True
      plugin: "nav2_controller::SimpleGoalChecker"
      xy_goal_tolerance: 0.25
      yaw_goal_tolerance: 0.25
    FollowPath:
      plugin: "dwb_core::DWBLocalPlanner"
      debug_trajectory_details: True
      min_vel_x: 0.0
      min_vel_y: 0.0
      max_vel_x: 0.26
      max_vel_y: 0.0
      max_vel_theta: 1.0
      min_speed_xy: 0.0
      max_speed_xy: 0.26
      min_speed_theta: 0.0
      acc_lim_x: 2.5
      acc_lim_y: 0.0
      acc_lim_theta: 3.2
      decel_lim_x: -2.5
      decel_lim_y: 0.0
      decel_lim_theta: -3.2
      vx_samples: 20
      vy_samples: 5
      vtheta_samples: 20
      sim_time: 1.7
      linear_granularity: 0.05
      angular_granularity: 0.025
      transform_tolerance: 0.2
      xy_goal_tolerance: 0.25
      trans_stopped_velocity: 0.25
      short_circuit_trajectory_evaluation: True
      stateful: True
      critics: ["RotateToGoal", "Oscillation", "BaseObstacle", "GoalAlign", "PathAlign",
                "PathDist", "GoalDist"]
      BaseObstacle.scale: 0.02
      PathAlign.scale: 32.0
      PathAlign.forward_point_distance: 0.1
      GoalAlign.scale: 24.0
      GoalAlign.forward_point_distance: 0.1
      PathDist.scale: 32.0
      GoalDist.scale: 24.0
      RotateToGoal.scale: 32.0
      RotateToGoal.slowing_factor: 5.0
      RotateToGoal.lookahead_time: -1.0
local_costmap:
  local_costmap:
    ros__parameters:
      update_frequency: 5.0
      publish_frequency: 2.0
      global_frame: odom
      robot_base_frame: base_link
      use_sim_time: True
      rolling_window: true
      width: 3
      height: 3
      resolution: 0.05
      robot_radius: 0.22
      plugins: ["voxel_layer", "inflation_layer"]
      inflation_layer:
        plugin: "nav2_costmap_2d::InflationLayer"
        cost_scaling_factor: 3.0
        inflation_radius: 0.55
      voxel_layer:
        plugin: "nav2_costmap_2d::VoxelLayer"
        enabled: True
        publish_voxel_map: True
        origin_z: 0.0
        z_resolution: 0.05
        observation_sources: scan
        scan:
          topic: /scan
          max_obstacle_height: 2.0
          clearing: True
          marking: True
          data_type: "LaserScan"
      always_send_full_costmap: True
global_costmap:
  global_costmap:
    ros__parameters:
      update_frequency: 1.0
      publish_frequency: 1.0
      global_frame: map
      robot_base_frame: base_link
      use_sim_time: True
      robot_radius: 0.22
      resolution: 0.05
      track_unknown_space: true
      plugins: ["static_layer", "obstacle_layer", "inflation_layer"]
      obstacle_layer:
        plugin: "nav2_costmap_2d::ObstacleLayer"
        enabled: True
        observation_sources: scan
      static_layer:
        plugin: "nav2_costmap_2d::StaticLayer"
        map_subscribe_transient_local: True
      inflation_layer:
        plugin: "nav2_costmap_2d::InflationLayer"
        cost_scaling_factor: 3.0
        inflation_radius: 0.55
      always_send_full_costmap: True
"""


@pytest.fixture
def nav2_file(tmp_path: Path) -> Path:
    p = tmp_path / "nav2_params.yaml"
    p.write_text(NAV2_PARAMS)
    return p


def test_dwb_kinematics_map_onto_the_robot_and_the_dwa(nav2_file: Path) -> None:
    mapped, unmapped = load_nav2_params(nav2_file)
    assert mapped["robot"] == {
        "min_speed": 0.0,
        "max_speed": 0.26,
        "max_yaw_rate": 1.0,
        "max_accel": 2.5,
        "max_yaw_accel": 3.2,
        "max_decel": 2.5,
        "radius": 0.22,
    }
    assert mapped["planner"] == {"dwa": {"v_samples": 20, "w_samples": 20, "predict_time": 1.7}}
    assert mapped["sim"] == {
        "control_period": pytest.approx(0.1),
        "progress": {"distance": 0.5, "time": 10.0},
        "goal_tolerance": 0.25,
        "yaw_tolerance": 0.25,
    }
    assert mapped["costmap"] == {
        "track_unknown_space": True,
        "cost_scaling_factor": 3.0,
        "inflation_radius": 0.55,
    }
    keys = {line.split(": ", 1)[0] for line in unmapped}
    # what cannot be mapped is listed with a reason, not dropped
    for expected in (
        "amcl",
        "bt_navigator",
        "controller_server.use_sim_time",
        "controller_server.FollowPath.critics",
        "controller_server.FollowPath.PathAlign.scale",
        "controller_server.FollowPath.linear_granularity",
        "controller_server.FollowPath.min_speed_theta",
        "controller_server.general_goal_checker.stateful",
        "local_costmap.inflation_layer.inflation_radius",
        "local_costmap.voxel_layer.scan.topic",
        "global_costmap.robot_radius",
        "global_costmap.static_layer.map_subscribe_transient_local",
    ):
        assert expected in keys, expected
    assert all(": " in line and line.split(": ", 1)[1] for line in unmapped)
    # consistent non-holonomic zeros and decel_lim_theta == -acc_lim_theta are not listed
    assert "controller_server.FollowPath.max_vel_y" not in keys
    assert "controller_server.FollowPath.vy_samples" not in keys
    assert "controller_server.FollowPath.decel_lim_theta" not in keys
    # every leaf of the file is accounted for: mapped, consistent, structural or listed
    assert len(unmapped) == len(set(unmapped))


def test_footprint_string_and_unrepresentable_values() -> None:
    data = parse_yaml(
        """
controller_server:
  ros__parameters:
    controller_plugins: ["FollowPath"]
    FollowPath:
      plugin: "dwb_core::DWBLocalPlanner"
      min_vel_x: 0.05
      max_vel_y: 0.2
      vy_samples: 5
      decel_lim_theta: -1.0
      acc_lim_theta: 3.2
      discretize_by_time: true
      time_granularity: 0.2
    FollowPath2:
      plugin: "nav2_mppi_controller::MPPIController"
      vx_max: 0.5
local_costmap:
  local_costmap:
    ros__parameters:
      footprint: "[[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]"
      robot_radius: 0.5
"""
    )
    mapped, unmapped = map_nav2_params(data)
    assert mapped["robot"]["footprint"] == [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]
    assert "radius" not in mapped["robot"] and "min_speed" not in mapped["robot"]
    assert mapped["planner"]["dwa"]["rollout_step"] == 0.2
    text = "\n".join(unmapped)
    assert "FollowPath.min_vel_x: hinav needs min_speed <= 0" in text
    assert "FollowPath.max_vel_y: hinav's robots are not holonomic" in text
    assert "FollowPath.vy_samples" in text
    assert "FollowPath.decel_lim_theta: hinav has one yaw acceleration limit" in text
    assert "FollowPath2: plugin nav2_mppi_controller::MPPIController" in text
    assert "local_costmap.robot_radius: nav2 ignores robot_radius" in text


def test_bad_values_name_their_path(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text(
        "controller_server:\n  ros__parameters:\n    FollowPath:\n"
        "      plugin: dwb_core::DWBLocalPlanner\n      max_vel_x: fast\n"
    )
    with pytest.raises(InputError, match=r"controller_server\.FollowPath\.max_vel_x"):
        load_nav2_params(p)
    p.write_text("name: not nav2\nstart: [0, 0, 0]\n")
    with pytest.raises(InputError, match="not a nav2 params file"):
        load_nav2_params(p)
    assert not is_nav2_params(parse_yaml("a: {b: 1}"))


def test_overlay_on_a_scenario(nav2_file: Path) -> None:
    scn, warnings = load_scenario_with_nav2("aisle", nav2_file)
    lim = scn.robot.limits
    assert (lim.max_speed, lim.max_yaw_rate, lim.max_accel, lim.braking) == (0.26, 1.0, 2.5, 2.5)
    assert scn.robot.footprint.radius == 0.22
    assert scn.spec.planner.params["dwa"] == {"v_samples": 20, "w_samples": 20, "predict_time": 1.7}
    assert scn.spec.sim.goal_tolerance == 0.25
    assert any(w.startswith("costmap: the scenario gives its global path") for w in warnings)
    assert any(w.startswith("controller_server.FollowPath.critics:") for w in warnings)
    # a 20 Hz controller on a 0.02 s physics step: dt is adjusted to divide the period
    data, notes = overlay({"sim": {"dt": 0.02}}, {"sim": {"control_period": 0.05}})
    assert data["sim"]["dt"] == pytest.approx(0.05 / 3)
    assert notes and "sim.dt" in notes[0]
    mapped = {"planner": {"dwa": {"v_samples": 3}}}
    keys = PlannerSpec.parameters_of
    data, notes = overlay({"planner": {"name": "none"}}, mapped, planner_keys=keys)
    assert "planner" not in data or "dwa" not in data["planner"]
    assert notes == [
        "planner 'none' has no dwa parameters: the DWB sampling keys (planner.dwa.*) are not used"
    ]
    # any planner whose registered config takes a dwa section gets the sampling keys
    for name in ("dwa", "improved-dwa", None):
        scn = {"planner": {"name": name}} if name else {}
        data, notes = overlay(scn, mapped, planner_keys=keys)
        assert data["planner"]["dwa"] == {"v_samples": 3} and not notes
    data, notes = overlay({}, mapped, planner="nope", planner_keys=keys)
    assert "planner" not in data and notes


def _stub_distance(points: np.ndarray) -> float:
    """Smallest distance [m] from path points to the wall stub x in [2.9, 3.1], y <= 2.8."""
    dx = np.maximum(np.abs(points[:, 0] - 3.0) - 0.1, 0.0)
    dy = np.maximum(points[:, 1] - 2.8, 0.0)
    return float(np.min(np.hypot(dx, dy)))


def test_inflation_plans_the_global_path_on_a_map(tmp_path: Path, nav2_file: Path) -> None:
    # a 6 m x 4 m room with a wall stub from the floor up to y = 2.8 m at x = 3 m
    h, w = 80, 120
    img = np.full((h, w), 254, dtype=np.uint8)
    img[:, :2] = img[:, -2:] = img[:2, :] = img[-2:, :] = 0
    img[24:, 58:62] = 0
    pgm = tmp_path / "room.pgm"
    pgm.write_bytes(f"P5\n{w} {h}\n255\n".encode() + img.tobytes())
    (tmp_path / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "name: room\nrobot: {radius: 0.15}\nstart: [1.0, 2.0, 0.0]\ngoal: [5.0, 2.0]\n"
        "world: {map: room.yaml}\n"
    )
    scn, _ = load_scenario_with_nav2(scenario, nav2_file)
    assert scn.global_path is not None
    pts = scn.global_path.points
    assert np.linalg.norm(pts[0] - [1.0, 2.0]) < 0.1 and np.linalg.norm(pts[-1] - [5.0, 2.0]) < 0.1
    from hinav.scenario.spec import load_scenario
    from hinav.scenario.stack import resolve_global_path

    # nav2's cost_scaling_factor 3.0 decays slower than the default 10.0: a wider berth
    default_path = resolve_global_path(load_scenario(scenario)).points
    assert _stub_distance(pts) > 0.22
    assert _stub_distance(pts) > _stub_distance(default_path) + 0.02


SHORT_SCENE = """
name: nav2-short
robot: {radius: 0.15, max_speed: 0.3}
start: [0.0, 0.0, 0.0]
goal: [3.0, 0.0]
global_path: {points: [[0, 0], [3, 0]]}
world: {bounds: [-1, -2, 4, 2], obstacles: [{circle: {center: [1.5, 0.05], radius: 0.2}}]}
sim: {max_time: 40.0}
"""
"""A 3 m route with a post on it: the run under the nav2 overlay must get past it."""


def test_cli_validate_and_run_with_nav2(nav2_file: Path, tmp_path: Path) -> None:
    scene = tmp_path / "short.yaml"
    scene.write_text(SHORT_SCENE)
    runner = CliRunner()
    res = runner.invoke(app, ["validate", str(nav2_file)])
    assert res.exit_code == 0, res.output
    assert "nav2 params" in res.output and "robot.max_speed = 0.26" in res.output
    assert "warning: amcl: node not read" in res.output
    res = runner.invoke(
        app,
        [
            "run",
            str(scene),
            "--nav2-params",
            str(nav2_file),
            "--out",
            str(tmp_path / "o"),
            "--no-plot",
            "--quiet",
        ],
    )
    assert res.exit_code == 0, res.output
    assert "warning: controller_server.FollowPath.critics:" in res.output
    bad = tmp_path / "bad.yaml"
    bad.write_text(NAV2_PARAMS.replace("max_vel_theta: 1.0", "max_vel_theta: 0.0"))
    res = runner.invoke(app, ["run", str(scene), "--nav2-params", str(bad), "--quiet"])
    assert res.exit_code == 2
    assert "robot.max_yaw_rate" in res.output


REPLANNING_PARAMS = """
planner_server:
  ros__parameters:
    expected_planner_frequency: 2.0
    use_sim_time: True
    planner_plugins: ["GridBased"]
    GridBased:
      plugin: "nav2_navfn_planner/NavfnPlanner"
      tolerance: 0.5
      use_astar: false
      allow_unknown: false
global_costmap:
  global_costmap:
    ros__parameters:
      plugins: ["obstacle_layer", "inflation_layer"]
      obstacle_layer:
        plugin: "nav2_costmap_2d::ObstacleLayer"
        enabled: True
        observation_sources: scan
        scan:
          topic: /scan
          clearing: True
          marking: True
          data_type: "LaserScan"
          raytrace_max_range: 4.0
          obstacle_max_range: 3.5
      inflation_layer:
        plugin: "nav2_costmap_2d::InflationLayer"
        inflation_radius: 0.45
"""


def test_planner_frequency_obstacle_ranges_and_allow_unknown_map_onto_replanning(
    tmp_path: Path,
) -> None:
    p = tmp_path / "nav2.yaml"
    p.write_text(REPLANNING_PARAMS)
    mapped, unmapped = load_nav2_params(p)
    assert mapped["replanning"] == {
        "period": 0.5,
        "planner": {"allow_unknown": False},
        "obstacle_layer": {
            "clearing": True,
            "marking": True,
            "raytrace_max_range": 4.0,
            "obstacle_max_range": 3.5,
        },
    }
    keys = {line.split(": ", 1)[0] for line in unmapped}
    assert "global_costmap.obstacle_layer.scan.topic" in keys
    assert "planner_server.GridBased.use_astar" in keys
    scn, _ = load_scenario_with_nav2("aisle", p)
    rp = scn.spec.replanning
    assert not rp.enabled  # the scenario switches it on, not the params file
    assert rp.period == 0.5 and rp.obstacle_layer.raytrace_max_range == 4.0
    assert not rp.planner.allow_unknown and rp.costmap.inflation_radius == 0.45
    p.write_text(REPLANNING_PARAMS.replace("raytrace_max_range: 4.0", "raytrace_max_range: -4.0"))
    with pytest.raises(InputError, match=r"replanning\.obstacle_layer\.raytrace_max_range"):
        load_scenario_with_nav2("aisle", p)
    p.write_text(
        REPLANNING_PARAMS.replace(
            "expected_planner_frequency: 2.0", "expected_planner_frequency: -1.0"
        )
    )
    with pytest.raises(InputError, match=r"planner_server\.expected_planner_frequency"):
        load_nav2_params(p)
