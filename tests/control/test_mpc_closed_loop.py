"""Closed-loop tracking with the MPC trackers (model.step plant, fake observations).

The plant is the trackers' own exact-arc model (``model.step``) driven like
:class:`hinav.sim.simulator.Simulator` drives it: ten physics steps per control period, in
each of which the velocity moves towards the command within the acceleration limits. The
command is therefore realised with a ramp (the MPC predicts a step), the only mismatch.
The bounds below are about three times the measured values (given beside them).

IAE (SPEC section 6) = sum over cycles of |error| T, error = robot position minus its
nearest point on the path, split into x and y [m s].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from hinav.control.mpc.tracker import MPCTracker, make_adaptive_mpc, make_mpc
from hinav.core.lidar import Scan
from hinav.core.models import Bicycle, Footprint, Robot, RobotLimits, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path, ProjectionTracker, round_corners
from hinav.interfaces.types import Reference, StackContext

T = 0.1
SUBSTEPS = 10
LIMITS = RobotLimits(max_speed=0.3, max_yaw_rate=1.0, max_accel=0.5, max_yaw_accel=2.0)


@dataclass
class Run:
    """Closed-loop results."""

    iae_x: float  # [m s]
    iae_y: float  # [m s]
    lateral: np.ndarray  # (K,) |lateral error| per cycle [m]
    commands: np.ndarray  # (K, 2)
    horizons: np.ndarray  # (K,) Np
    duration: float  # [s]
    end_distance: float  # [m]

    @property
    def iae(self) -> float:
        return self.iae_x + self.iae_y


def run(
    make: Any,
    path: Path,
    params: dict[str, Any] | None = None,
    *,
    model: Unicycle | None = None,
    start: np.ndarray | None = None,
    max_time: float = 40.0,
    yaw_gain: float = 1.0,
) -> Run:
    model = model or Unicycle(limits=LIMITS)
    robot = Robot(model=model, footprint=Footprint.circle(0.15))
    ctx = StackContext(robot=robot, global_path=path, goal=path.end, control_period=T)
    tracker: MPCTracker = make(params or {}, ctx)
    pose = np.array([*path.start, float(path.heading_at(0.0))]) if start is None else start
    pose = np.asarray(pose, dtype=float)
    velocity = np.zeros(2)
    proj = ProjectionTracker()
    ref = Reference(path=path, kind="global", version=0, speed=0.3, goal=path.end)
    empty = np.zeros(0)
    ex, ey, lat, cmds, nps = [], [], [], [], []
    t = 0.0
    lim = model.limits
    dt = T / SUBSTEPS
    while t < max_time:
        scan = Scan.from_arrays(empty, empty, pose=pose, range_max=5.0, time=t)
        obs = Observation(time=t, pose=pose.copy(), velocity=velocity.copy(), scan=scan)
        out = tracker.track(obs, ref)
        assert out.info["fallback"] == "none", out.info
        cmd = out.command
        for _ in range(SUBSTEPS):  # the drive follows the command within its limits
            a = lim.max_accel if abs(cmd[0]) > abs(velocity[0]) else lim.braking
            velocity[0] += np.clip(cmd[0] - velocity[0], -a * dt, a * dt)
            velocity[1] += np.clip(
                cmd[1] - velocity[1], -lim.max_yaw_accel * dt, lim.max_yaw_accel * dt
            )
            pose = model.step(pose, velocity * np.array([1.0, yaw_gain]), dt)
        pose[2] = np.pi - np.mod(np.pi - pose[2], 2.0 * np.pi)  # observed yaw is wrapped
        t += T
        p = proj.project(path, pose, 0)
        ex.append(abs(pose[0] - p.point[0]))
        ey.append(abs(pose[1] - p.point[1]))
        lat.append(abs(p.lateral))
        cmds.append(cmd.copy())
        nps.append(int(out.info["np"]))
        if np.linalg.norm(pose[:2] - path.end) < 0.05 and abs(velocity[0]) < 1e-3:
            break  # stopped at the goal (the IAE must not integrate a parked robot)
    return Run(
        iae_x=float(np.sum(ex) * T),
        iae_y=float(np.sum(ey) * T),
        lateral=np.asarray(lat),
        commands=np.asarray(cmds),
        horizons=np.asarray(nps),
        duration=t,
        end_distance=float(np.linalg.norm(pose[:2] - path.end)),
    )


def straight_path() -> Path:
    return Path(np.column_stack([np.linspace(0.0, 6.0, 121), np.zeros(121)]))


def circle_path(radius: float = 1.5) -> Path:
    a = np.linspace(-np.pi / 2, 1.3 * np.pi, 360)
    return Path(np.column_stack([radius * np.cos(a), radius * np.sin(a) + radius]))


def curvy_path() -> Path:
    x = np.linspace(0.0, 8.0, 321)
    return Path(np.column_stack([x, 0.6 * np.sin(2.0 * np.pi * x / 5.0)]))


def s_bend_path() -> Path:
    """An avoidance-like S-bend: a 0.5 m side step around an obstacle, corners r = 0.4 m."""
    pts = np.array([[0, 0], [2, 0], [2.6, 0.5], [3.6, 0.5], [4.2, 0], [6, 0]], dtype=float)
    return Path(round_corners(pts, 0.4, 0.02)).resample(0.02)


@pytest.mark.parametrize("make", [make_mpc, make_adaptive_mpc])
def test_straight_line_is_tracked_exactly_from_the_path(make: Any) -> None:
    r = run(make, straight_path())
    assert np.max(r.lateral) < 1e-3  # measured: 0 (exact model, exact state)
    assert r.end_distance < 0.03  # stops at the end (measured 7 mm / 0 mm)
    lim = LIMITS
    dv = np.diff(np.vstack([[0.0, 0.0], r.commands]), axis=0)
    assert np.all(dv[:, 0] <= lim.max_accel * T + 1e-9)
    assert np.all(dv[:, 0] >= -lim.braking * T - 1e-9)
    assert np.all(np.abs(dv[:, 1]) <= lim.max_yaw_accel * T + 1e-9)


@pytest.mark.parametrize("make", [make_mpc, make_adaptive_mpc])
def test_straight_line_offset_shrinks(make: Any) -> None:
    r = run(make, straight_path(), start=np.array([0.0, 0.05, 0.0]), max_time=25.0)
    # The rejoining reference leads back onto the path: 0.05 m -> 0.1 mm (standard) and
    # 0 (adaptive) over the 6 m line, never growing.
    assert np.all(np.diff(r.lateral) <= 1e-6)
    assert r.lateral[-1] < 0.002
    # With the states on the path, eq. 19's Q = 0.8 I (Table 1) over a 1 s horizon trades
    # lateral error against heading error, so the offset decays slowly (standard MPC); the
    # horizon-invariant cost's terminal cost is the LQR value of the error beyond the
    # horizon, which knows that a lateral offset costs for a long time, so it returns.
    slow = run(
        make, straight_path(), {"rejoin_distance": 0.0}, start=np.array([0.0, 0.05, 0.0]),
        max_time=25.0,
    )  # fmt: skip
    assert np.all(np.diff(slow.lateral) <= 1e-6)
    assert 0.01 < slow.lateral[-1] < 0.7 * 0.05
    if make is make_adaptive_mpc:
        invariant = {"terminal_cost": "riccati", "input_stages": "prediction"}
        back = run(
            make, straight_path(), {"rejoin_distance": 0.0, **invariant},
            start=np.array([0.0, 0.05, 0.0]), max_time=25.0,
        )  # fmt: skip
        assert back.lateral[-1] < 0.002


@pytest.mark.parametrize("make", [make_mpc, make_adaptive_mpc])
def test_circle_is_tracked_within_a_centimetre(make: Any) -> None:
    r = run(make, circle_path())
    # measured: mean 3.1 mm / max 6.9 mm (standard), 1.7 mm / 3.5 mm (adaptive)
    assert np.mean(r.lateral) < 0.01
    assert np.max(r.lateral) < 0.02
    assert r.end_distance < 0.03


def test_bicycle_tracks_the_circle_within_its_steering_limit() -> None:
    model = Bicycle(limits=LIMITS, wheelbase=0.3, max_steer=0.6)
    r = run(make_mpc, circle_path(), model=model)
    assert np.mean(r.lateral) < 0.01  # measured 3.0 mm
    k = np.tan(0.6) / 0.3
    assert np.all(np.abs(r.commands[:, 1]) <= k * r.commands[:, 0] + 1e-9)


@pytest.mark.parametrize("make", [make_mpc, make_adaptive_mpc])
def test_path_along_minus_x_across_the_heading_seam(make: Any) -> None:
    # heading pi: the observed yaw flips between +pi and -pi every other cycle
    path = Path(np.column_stack([np.linspace(0.0, -4.0, 81), 0.02 * np.sin(np.linspace(0, 6, 81))]))
    r = run(make, path, start=np.array([0.0, 0.01, -np.pi + 0.02]))
    assert np.max(np.abs(r.commands[:, 1])) < 0.3  # never spins round (measured 0.085)
    assert np.max(r.lateral) < 0.03  # measured 9.9 mm
    assert r.end_distance < 0.03


def sharp_s_bend_path() -> Path:
    """The same side step as a raw polyline (a DWA-like path with abrupt curvature)."""
    pts = np.array([[0, 0], [2, 0], [2.6, 0.5], [3.6, 0.5], [4.2, 0], [6, 0]], dtype=float)
    return Path(pts).resample(0.02)


def test_adaptive_vs_standard_iae(capsys: pytest.CaptureFixture[str]) -> None:
    """Print the IAE of the standard and the adaptive MPC (both readings of p_r) on three
    paths; assert that horizon_end beats preview on both S-bends (the avoidance case the
    adaptation is for) and loose bounds. The figures themselves are printed, not typed here.
    """
    rows = []
    paths = (("curvy", curvy_path()), ("s-bend", s_bend_path()), ("polyline", sharp_s_bend_path()))
    for name, path in paths:
        std = run(make_mpc, path)
        end = run(make_adaptive_mpc, path, {"reference_point": "horizon_end"})
        pre = run(make_adaptive_mpc, path, {"reference_point": "preview"})
        rows.append((name, std, end, pre))
        if name != "curvy":
            assert end.iae < pre.iae
        assert std.iae < 0.2 and end.iae < 0.2
    with capsys.disabled():
        for name, std, end, pre in rows:
            print(
                f"\n[IAE x/y m s] {name}: standard {std.iae_x:.4f}/{std.iae_y:.4f} "
                f"({std.duration:.1f} s)  adaptive horizon_end {end.iae_x:.4f}/{end.iae_y:.4f} "
                f"(mean Np {end.horizons.mean():.1f}, {end.duration:.1f} s)  "
                f"adaptive preview {pre.iae_x:.4f}/{pre.iae_y:.4f} ({pre.duration:.1f} s)"
            )


def test_adaptive_helps_on_the_polyline_s_bend_with_a_model_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """With a plant that turns 20 % less than commanded (wheel slip, a wrong wheelbase),
    the adaptive MPC (horizon_end reading) tracks the DWA-like polyline S-bend better than
    the standard one on both axes with the reference states on the path (``rejoin_distance:
    0``, the paper's reading; asserted). With the default rejoining reference the figures
    are printed, not asserted.
    """
    path = sharp_s_bend_path()
    on_path = {"rejoin_distance": 0.0}
    std = run(make_mpc, path, on_path, yaw_gain=0.8)
    ada = run(make_adaptive_mpc, path, {"reference_point": "horizon_end", **on_path}, yaw_gain=0.8)
    assert ada.iae_x < std.iae_x and ada.iae_y < std.iae_y
    std_r = run(make_mpc, path, yaw_gain=0.8)
    ada_r = run(make_adaptive_mpc, path, {"reference_point": "horizon_end"}, yaw_gain=0.8)
    with capsys.disabled():
        for label, a, b in (("on the path", std, ada), ("rejoining", std_r, ada_r)):
            print(
                f"\n[IAE x/y m s, yaw gain 0.8, {label}] polyline: standard "
                f"{a.iae_x:.4f}/{a.iae_y:.4f} ({a.duration:.1f} s)  adaptive "
                f"{b.iae_x:.4f}/{b.iae_y:.4f} ({b.duration:.1f} s)"
            )
