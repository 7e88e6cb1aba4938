"""Delay compensation (control.mpc.delay): the state the next command meets, by the plant
itself, and the closed loop on a plant with a dead time."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hinav.control.mpc.delay import CommandHistory, predict_through_delay
from hinav.control.mpc.tracker import make_adaptive_mpc, make_mpc
from hinav.core.drive import Actuation, drive_response
from hinav.core.lidar import Scan
from hinav.core.models import Footprint, Robot, RobotLimits, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path, ProjectionTracker, round_corners
from hinav.interfaces.types import Reference, StackContext

T, DT = 0.1, 0.02
FAST = RobotLimits(max_speed=1.0, max_yaw_rate=2.0, max_accel=50.0, max_yaw_accel=50.0)
LIMITS = RobotLimits(max_speed=0.3, max_yaw_rate=1.0, max_accel=0.5, max_yaw_accel=2.0)


def _plant_step(
    model: Unicycle, act: Actuation, pose: np.ndarray, vel: np.ndarray, command: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One control period of the simulator's physics (Simulator._physics_step)."""
    for _ in range(round(T / DT)):
        vel = drive_response(model, vel, act(command), DT)
        pose = model.step(pose, vel, DT)
    return pose, vel


def test_no_delay_predicts_nothing() -> None:
    pose, vel = np.array([1.0, 2.0, 0.3]), np.array([0.2, 0.1])
    p, v = predict_through_delay(Unicycle(), pose, vel, [], 5.0, 0.0, 0.1)
    np.testing.assert_array_equal(p, pose)
    np.testing.assert_array_equal(v, vel)


@pytest.mark.parametrize(("delay", "tau"), [(0.1, 0.0), (0.1, 0.1), (0.2, 0.05)])
def test_the_prediction_is_where_the_plant_is_after_the_dead_time(delay: float, tau: float) -> None:
    """With accelerations far above the commands' steps the measured velocity is the lag's
    state, so predicting with the commands in flight gives the pose the plant reaches
    ``delay`` later whatever it is commanded then (to round-off)."""
    model = Unicycle(limits=FAST)
    act = Actuation(delay, tau, DT)
    rng = np.random.default_rng(3)
    pose, vel = np.zeros(3), np.zeros(2)
    history = CommandHistory(delay + 2 * T)
    poses, vels = [pose], [vel]
    for k in range(30):
        command = np.array([rng.uniform(0.0, 0.5), rng.uniform(-1.0, 1.0)])
        history.add(k * T, command)
        pose, vel = _plant_step(model, act, pose, vel, command)
        poses.append(pose)
        vels.append(vel)
        if k >= 10:
            # at t = (k + 1) T, before this cycle's command: the prediction over the delay
            pred, v = predict_through_delay(
                model, poses[-1], vels[-1], history.items(), (k + 1) * T, delay, tau
            )
            # the plant over the same time, driven by anything (it acts only later)
            ahead = Actuation(delay, tau, DT)
            ahead._queue, ahead._state = type(act._queue)(act._queue), act._state.copy()
            p2, v2 = poses[-1], vels[-1]
            for _ in range(round(delay / DT)):
                v2 = drive_response(model, v2, ahead(np.array([9.0, -9.0])), DT)
                p2 = model.step(p2, v2, DT)
            np.testing.assert_allclose(pred, p2, atol=1e-12)
            np.testing.assert_allclose(v, v2, atol=1e-12)


def test_history_keeps_the_commands_in_flight() -> None:
    h = CommandHistory(0.3)
    for k in range(10):
        h.add(0.1 * k, np.array([k, 0.0]))
    assert [round(t, 6) for t, _ in h.items()] == [0.6, 0.7, 0.8, 0.9]
    h.reset()
    assert h.items() == []


def _closed_loop(make: Any, params: dict[str, Any], delay: float, tau: float) -> float:
    """IAE [m s] of the lateral error along an S-bend on a plant with dead time and lag."""
    pts = np.array([[0, 0], [2, 0], [2.6, 0.5], [3.6, 0.5], [4.2, 0], [6, 0]], dtype=float)
    path = Path(round_corners(pts, 0.4, 0.02)).resample(0.02)
    model = Unicycle(limits=LIMITS)
    robot = Robot(
        model=model,
        footprint=Footprint.circle(0.15),
        actuation_delay=delay,
        actuation_time_constant=tau,
    )
    ctx = StackContext(robot=robot, global_path=path, goal=path.end, control_period=T)
    tracker = make(params, ctx)
    act = Actuation(delay, tau, DT)
    pose, vel = np.array([0.0, 0.0, 0.0]), np.zeros(2)
    ref = Reference(path=path, kind="global", version=0, speed=0.3, goal=path.end)
    proj = ProjectionTracker()
    iae, t = 0.0, 0.0
    empty = np.zeros(0)
    while t < 30.0:
        scan = Scan.from_arrays(empty, empty, pose=pose, range_max=5.0, time=t)
        out = tracker.track(Observation(time=t, pose=pose.copy(), velocity=vel, scan=scan), ref)
        pose, vel = _plant_step(model, act, pose, vel, out.command)
        t = round(t + T, 9)
        iae += abs(proj.project(path, pose, 0).lateral) * T
        if np.linalg.norm(pose[:2] - path.end) < 0.05 and abs(vel[0]) < 1e-3:
            break
    return iae


@pytest.mark.parametrize("make", [make_mpc, make_adaptive_mpc])
def test_compensating_the_dead_time_tracks_better(make: Any) -> None:
    """0.2 s dead time and a 0.1 s lag: solving from the measured state the MPC plans for a
    moment already past and overshoots each bend; from the predicted state it does not."""
    plain = _closed_loop(make, {"delay_compensation": False}, 0.2, 0.1)
    compensated = _closed_loop(make, {}, 0.2, 0.1)
    assert compensated < 0.7 * plain
