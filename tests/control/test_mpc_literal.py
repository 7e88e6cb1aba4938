"""The paper's literal reading of the adaptive MPC (eq. 30's reference point as the start
of the reference, ``reference_point: preview``) against the default, at a 90 deg corner."""

from __future__ import annotations

from typing import Any

import numpy as np

from hinav.bench.suites.paper_tracking import LITERAL_PARAMS
from hinav.control.mpc.tracker import make_adaptive_mpc
from hinav.core.lidar import Scan
from hinav.core.models import Footprint, Robot, RobotLimits, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path, ProjectionTracker, round_corners
from hinav.interfaces.types import Reference, StackContext

T, SUBSTEPS = 0.1, 5
LIMITS = RobotLimits(max_speed=0.3, max_yaw_rate=1.0, max_accel=0.5, max_yaw_accel=2.0)


def _corner() -> Path:
    """4 m east, then a left turn of 90 deg (corner radius 0.5 m), then 4 m north."""
    pts = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]])
    return Path(round_corners(pts, 0.5, 0.02)).resample(0.02)


def _lateral(params: dict[str, Any]) -> np.ndarray:
    """Signed lateral offset [m] per cycle (positive: left of the path, inside the turn)."""
    path = _corner()
    model = Unicycle(limits=LIMITS)
    robot = Robot(model=model, footprint=Footprint.circle(0.15))
    ctx = StackContext(robot=robot, global_path=path, goal=path.end, control_period=T)
    tracker = make_adaptive_mpc(params, ctx)
    pose, vel = np.array([0.0, 0.0, 0.0]), np.zeros(2)
    ref = Reference(path=path, kind="global", version=0, speed=0.3, goal=path.end)
    proj = ProjectionTracker()
    empty = np.zeros(0)
    out, t = [], 0.0
    dt = T / SUBSTEPS
    while t < 40.0 and np.linalg.norm(pose[:2] - path.end) > 0.05:
        scan = Scan.from_arrays(empty, empty, pose=pose, range_max=5.0, time=t)
        cmd = tracker.track(Observation(time=t, pose=pose, velocity=vel, scan=scan), ref).command
        for _ in range(SUBSTEPS):
            a = np.array([LIMITS.max_accel, LIMITS.max_yaw_accel]) * dt
            vel = vel + np.clip(cmd - vel, -a, a)
            pose = model.step(pose, vel, dt)
        t += T
        out.append(proj.project(path, pose, 0).lateral)
    return np.asarray(out)


def test_the_literal_reference_point_cuts_the_corner() -> None:
    """Starting the reference at p_r, d_f ahead of the robot, pulls it inside the bend:
    the corner is cut by several times more than the default's (whose reference starts
    at the nearest point and whose horizon alone reaches p_r)."""
    literal = _lateral(dict(LITERAL_PARAMS))
    default = _lateral({})
    assert LITERAL_PARAMS["reference_point"] == "preview"
    inside_literal, inside_default = float(np.max(literal)), float(np.max(default))
    assert inside_literal > 0.02  # centimetres inside the turn
    assert inside_literal > 3.0 * max(inside_default, 1e-3)
    assert float(np.sum(np.abs(literal))) > 2.0 * float(np.sum(np.abs(default)))
