"""The simulator: physics truths, collisions, goal, progress checker, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from hinav.core.drive import drive_response
from hinav.core.models import RobotLimits, Unicycle
from hinav.errors import NumericalError
from hinav.scenario.spec import ScenarioSpec, build_scenario
from hinav.sim.simulator import STRUCK_AT_REST, Simulator, Status


def scenario(**over: object) -> ScenarioSpec:
    data: dict[str, object] = {
        "name": "t",
        "robot": {"radius": 0.15, "max_speed": 1.0, "max_accel": 100.0, "max_yaw_accel": 100.0},
        "start": [0.0, 0.0, 0.0],
        "goal": [50.0, 0.0],
        "world": {"bounds": [-5.0, -5.0, 60.0, 5.0], "obstacles": []},
        "sim": {"dt": 0.02, "control_period": 0.1, "max_time": 100.0},
    }
    data.update(over)
    return ScenarioSpec.model_validate(data)


def test_two_seconds_at_one_metre_per_second_moves_two_metres() -> None:
    sim = Simulator(build_scenario(scenario()))
    sim.reset(seed=0)
    for _ in range(20):
        sim.step(np.array([1.0, 0.0]))
    assert sim.time == pytest.approx(2.0)
    # huge accelerations: one physics step to reach 1 m/s
    np.testing.assert_allclose(sim.pose, [2.0, 0.0, 0.0], atol=1e-9)


def test_acceleration_limit_shapes_the_start() -> None:
    spec = scenario(robot={"radius": 0.15, "max_speed": 1.0, "max_accel": 0.5})
    sim = Simulator(build_scenario(spec))
    sim.reset(seed=0)
    for _ in range(10):  # 1 s at 0.5 m/s^2 from rest
        sim.step(np.array([1.0, 0.0]))
    assert sim.velocity[0] == pytest.approx(0.5)
    assert sim.pose[0] == pytest.approx(0.25, abs=0.01)  # 1/2 a t^2


def test_collision_terminates() -> None:
    spec = scenario(
        world={
            "bounds": [-5, -5, 60, 5],
            "obstacles": [{"circle": {"center": [2.0, 0.0], "radius": 0.3}}],
        }
    )
    sim = Simulator(build_scenario(spec))
    sim.reset(seed=0)
    terminated = False
    for _ in range(100):
        _, _, terminated, truncated, _info = sim.step(np.array([1.0, 0.0]))
        if terminated or truncated:
            break
    assert terminated and sim.status is Status.COLLIDED
    assert sim.collision_reason == "hit an obstacle"  # it drove into it
    # stopped at contact: centre 0.45 m before the obstacle centre, within one step
    assert 2.0 - 0.45 - 0.021 <= sim.pose[0] <= 2.0 - 0.45 + 0.021


def test_moving_obstacle_hits_a_standing_robot() -> None:
    person = {
        "moving": {
            "circle": {"radius": 0.25},
            "waypoints": [[3.0, 3.0], [0.0, 3.0], [0.0, -3.0]],
            "speed": 1.0,
            "mode": "once",
        }
    }
    spec = scenario(world={"bounds": [-5, -5, 60, 5], "obstacles": [person]})
    sim = Simulator(build_scenario(spec))
    sim.reset(seed=0)
    for _ in range(100):
        _, _, terminated, _, _ = sim.step(np.array([0.0, 0.0]))
        if terminated:
            break
    assert sim.status is Status.COLLIDED
    assert sim.collision_reason == STRUCK_AT_REST  # a collision, but the person's doing
    assert 3.0 + 3.0 - 0.4 - 0.05 <= sim.time <= 3.0 + 3.0 - 0.4 + 0.15


def test_goal_reached() -> None:
    sim = Simulator(build_scenario(scenario(goal=[1.0, 0.0])))
    sim.reset(seed=0)
    for _ in range(30):
        _, _, terminated, _, _ = sim.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert sim.status is Status.SUCCEEDED
    assert sim.distance_to_goal() <= 0.2


def test_timeout_and_stuck() -> None:
    sim = Simulator(build_scenario(scenario(sim={"max_time": 1.0})))
    sim.reset(seed=0)
    for _ in range(20):
        _, _, _, truncated, _ = sim.step(np.array([0.01, 0.0]))
        if truncated:
            break
    assert sim.status is Status.TIMEOUT
    sim = Simulator(build_scenario(scenario(sim={"progress": {"distance": 0.3, "time": 2.0}})))
    sim.reset(seed=0)
    for _ in range(100):
        _, _, _, truncated, _ = sim.step(np.array([0.0, 0.5]))  # spinning on the spot
        if truncated:
            break
    assert sim.status is Status.STUCK
    assert sim.time == pytest.approx(2.1, abs=0.11)


def test_leaving_bounds_is_a_collision() -> None:
    sim = Simulator(build_scenario(scenario(start=[0.0, 4.0, np.pi / 2])))
    sim.reset(seed=0)
    for _ in range(20):
        _, _, terminated, _, info = sim.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert sim.status is Status.COLLIDED
    assert "bounds" in info["collision_reason"]


def test_non_finite_command_is_refused() -> None:
    sim = Simulator(build_scenario(scenario()))
    sim.reset(seed=0)
    with pytest.raises(NumericalError):
        sim.step(np.array([np.nan, 0.0]))


def test_same_seed_same_scans() -> None:
    spec = scenario(
        sensor={"lidar": {"noise_std": 0.05}},
        world={
            "bounds": [-5, -5, 60, 5],
            "obstacles": [{"circle": {"center": [3.0, 1.0], "radius": 0.3}}],
        },
    )
    scn = build_scenario(spec)
    a, b = Simulator(scn), Simulator(scn)
    oa, _ = a.reset(seed=7)
    ob, _ = b.reset(seed=7)
    for _ in range(5):
        oa = a.step(np.array([0.5, 0.1]))[0]
        ob = b.step(np.array([0.5, 0.1]))[0]
    np.testing.assert_array_equal(oa.scan.ranges, ob.scan.ranges)
    c = Simulator(scn)
    c.reset(seed=8)
    oc = c.step(np.array([0.5, 0.1]))[0]
    assert not np.array_equal(oc.scan.ranges, a.step(np.array([0.5, 0.1]))[0].scan.ranges)


def test_the_drive_model_ramps_within_the_acceleration_limits() -> None:
    """One drive model for the simulator and the safety layer, checked by hand."""
    limits = RobotLimits(max_speed=0.5, max_accel=0.5, max_decel=1.0, max_yaw_accel=2.0)
    model = Unicycle(limits=limits)
    vel = np.zeros(2)
    speeds, yaw_rates = [], []
    for _ in range(6):  # a step to (0.5 m/s, 1 rad/s) from rest, 0.2 s steps
        vel = drive_response(model, vel, np.array([0.5, 1.0]), 0.2)
        speeds.append(float(vel[0]))
        yaw_rates.append(float(vel[1]))
    # +0.1 m/s (max_accel dt) per step up to the target; +0.4 rad/s (max_yaw_accel dt),
    # saturated at max_yaw_rate = 1 rad/s
    np.testing.assert_allclose(speeds, [0.1, 0.2, 0.3, 0.4, 0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose(yaw_rates, [0.4, 0.8, 1.0, 1.0, 1.0, 1.0], atol=1e-12)
    # braking (towards zero, or reversing) at max_decel: -0.2 m/s per 0.2 s step
    np.testing.assert_allclose(
        drive_response(model, np.array([0.5, 0.0]), np.array([-0.3, 0.0]), 0.2), [0.3, 0.0]
    )
    # the command beyond the limits is saturated: 0.5 m/s at most
    np.testing.assert_allclose(
        drive_response(model, np.array([0.45, 0.0]), np.array([2.0, 0.0]), 0.2), [0.5, 0.0]
    )
    # broadcast over a batch of velocities
    batch = drive_response(model, np.array([[0.0, 0.0], [0.5, 1.0]]), np.zeros(2), 0.2)
    np.testing.assert_allclose(batch, [[0.0, 0.0], [0.3, 0.6]], atol=1e-12)


def test_the_simulator_follows_the_drive_model() -> None:
    sim = Simulator(build_scenario(scenario(robot={"radius": 0.15, "max_speed": 1.0})))
    sim.reset(seed=0)
    model = sim.robot.model
    dt = sim.settings.dt
    vel = np.zeros(2)
    for cmd in ([1.0, 0.5], [1.0, 0.5], [0.2, -1.0], [0.0, 0.0]):
        sim.step(np.array(cmd))
        for _ in range(sim.settings.substeps):
            vel = drive_response(model, vel, model.saturate(np.array(cmd)), dt)
        np.testing.assert_array_equal(sim.velocity, vel)
