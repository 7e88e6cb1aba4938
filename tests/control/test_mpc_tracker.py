"""The MPC trackers: registration, horizons, info, resets and the fallback chain."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hinav.control.mpc import tracker as mpc_tracker
from hinav.control.mpc.tracker import MPCTracker, stop_command
from hinav.core.lidar import Scan
from hinav.core.models import Bicycle, Footprint, Robot, RobotLimits, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.errors import InputError
from hinav.interfaces.control import SolveStatus
from hinav.interfaces.registry import CONTROLLERS
from hinav.interfaces.types import Reference, StackContext

T = 0.1
LIMITS = RobotLimits(max_speed=0.3, max_yaw_rate=1.0, max_accel=0.5, max_decel=0.5)


def make_mpc(params: dict[str, Any], ctx: StackContext) -> MPCTracker:
    tracker = mpc_tracker.make_mpc(params, ctx)
    assert isinstance(tracker, MPCTracker)
    return tracker


def make_adaptive_mpc(params: dict[str, Any], ctx: StackContext) -> MPCTracker:
    tracker = mpc_tracker.make_adaptive_mpc(params, ctx)
    assert isinstance(tracker, MPCTracker)
    return tracker


def context(path: Path, model: Unicycle | None = None) -> StackContext:
    robot = Robot(model=model or Unicycle(limits=LIMITS), footprint=Footprint.circle(0.15))
    return StackContext(robot=robot, global_path=path, goal=path.end, control_period=T, seed=7)


def observe(pose: np.ndarray, velocity: np.ndarray, t: float = 0.0) -> Observation:
    empty = np.zeros(0)
    scan = Scan.from_arrays(empty, empty, pose=pose, range_max=5.0, time=t)
    return Observation(time=t, pose=pose.copy(), velocity=velocity.copy(), scan=scan)


def reference(path: Path, *, version: int = 0, kind: str = "global", **kw: Any) -> Reference:
    return Reference(path=path, kind=kind, version=version, speed=0.3, goal=path.end, **kw)


def s_curve() -> Path:
    x = np.linspace(0.0, 8.0, 321)
    return Path(np.column_stack([x, 0.6 * np.sin(2.0 * np.pi * x / 5.0)]))


def straight(length: float = 6.0) -> Path:
    return Path(np.column_stack([np.linspace(0.0, length, 121), np.zeros(121)]))


class Loop:
    """Closed loop of a tracker with the exact model (commands applied as issued)."""

    def __init__(self, tracker: MPCTracker, pose: np.ndarray) -> None:
        self.tracker = tracker
        self.pose = pose.astype(float)
        self.velocity = np.zeros(2)
        self.t = 0.0

    def step(self, ref: Reference) -> tuple[np.ndarray, dict[str, Any]]:
        out = self.tracker.track(observe(self.pose, self.velocity, self.t), ref)
        self.velocity = out.command.copy()
        self.pose = self.tracker.model.step(self.pose, out.command, T)
        self.t += T
        return out.command, out.info


def test_both_trackers_are_registered() -> None:
    assert "mpc" in CONTROLLERS and "adaptive-mpc" in CONTROLLERS
    tracker = CONTROLLERS.get("mpc")({}, context(straight()))
    assert isinstance(tracker, MPCTracker) and tracker.name == "mpc"


def test_params_are_validated_with_their_path() -> None:
    ctx = context(straight())
    with pytest.raises(InputError, match=r"controller\.kappa1"):
        make_mpc({"kappa1": 0.1}, ctx)  # the standard MPC has no adaptation
    with pytest.raises(InputError, match=r"controller\.horizon"):
        make_mpc({"horizon": 0}, ctx)
    with pytest.raises(InputError, match=r"controller\.reference_point"):
        make_adaptive_mpc({"reference_point": "far"}, ctx)
    with pytest.raises(InputError, match=r"controller\.backend"):
        make_adaptive_mpc({"backend": "nope"}, ctx)
    with pytest.raises(InputError):
        make_adaptive_mpc({"np_min": 12, "np_max": 8}, ctx)


def test_standard_mpc_keeps_np_and_nc_at_ten() -> None:
    path = s_curve()
    tracker = make_mpc({}, context(path))
    loop = Loop(tracker, np.array([0.0, 0.05, 0.7]))
    for _ in range(40):
        _, info = loop.step(reference(path))
        assert info["np"] == 10 and info["nc"] == 10
        assert info["solver_status"] == "success" and info["fallback"] == "none"
    assert tracker.constructions == 1


def test_adaptive_horizons_vary_without_rebuilding() -> None:
    path = s_curve()
    tracker = make_adaptive_mpc({}, context(path))
    built = tracker.constructions
    assert built == 16  # one solver per Np in 5..20, all at construction
    loop = Loop(tracker, np.array([0.0, 0.0, 1.0]))
    seen = set()
    for _ in range(120):
        _, info = loop.step(reference(path))
        assert info["solver_status"] == "success"
        assert info["nc"] == int(np.ceil(0.4 * int(info["np"]) - 1e-9))
        seen.add(int(info["np"]))
    assert len(seen) >= 4  # Np changed from cycle to cycle (speed up from rest, bends)
    assert tracker.constructions == built


def test_info_keys_and_prediction() -> None:
    path = s_curve()
    tracker = make_adaptive_mpc({}, context(path))
    out = tracker.track(observe(np.array([0.0, 0.0, 1.0]), np.zeros(2)), reference(path))
    for key in ("np", "nc", "d_f", "solver_status", "fallback", "iterations"):
        assert key in out.info
    assert "solve_ms" not in out.info  # wall-clock times are kept apart from the log's info
    assert isinstance(out.timing["solve_ms"], float) and out.timing["solve_ms"] > 0.0
    assert isinstance(out.info["solver_status"], str) and isinstance(out.info["fallback"], str)
    assert out.prediction is not None
    assert out.prediction.shape == (int(out.info["np"]) + 1, 3)


def test_lookahead_resets_when_the_reference_switches() -> None:
    x = np.linspace(0.0, 6.0, 301)
    wiggle = Path(np.column_stack([x, 0.3 * np.sign(np.sin(2.0 * x)) * np.sin(2.0 * x) ** 2]))
    tracker = make_adaptive_mpc({"horizon_rule": "paper"}, context(wiggle))
    loop = Loop(tracker, np.array([0.0, 0.0, 0.0]))
    grown = False
    for _ in range(80):
        loop.step(reference(wiggle))
        grown = grown or tracker.lookahead > 0.2
    assert grown  # the curvature changes of the wiggle grew d_f at some point
    while tracker.lookahead <= 0.2:
        loop.step(reference(wiggle))
    _, info = loop.step(reference(wiggle, version=1, kind="local"))
    assert info["horizon_reset"] == 1
    # reset to d_fmin, then at most one update (eq. 27) in the same cycle
    assert float(info["d_f"]) <= 0.15 + float(info["delta_c"]) + 1e-12


def test_reset_on_kind_ignores_version_bumps() -> None:
    path = s_curve()
    tracker = make_adaptive_mpc({"reset_on": "kind"}, context(path))
    loop = Loop(tracker, np.array([0.0, 0.0, 1.0]))
    loop.step(reference(path, version=0))
    _, info = loop.step(reference(path, version=1))
    assert "horizon_reset" not in info
    _, info = loop.step(reference(path, version=2, kind="local"))
    assert info["horizon_reset"] == 1


def _cruise(tracker: MPCTracker, path: Path, cycles: int) -> Loop:
    loop = Loop(tracker, np.array([0.0, 0.0, 0.0]))
    for _ in range(cycles):
        loop.step(reference(path, stop_at_end=False))
    return loop


@pytest.mark.parametrize("make", [make_mpc, make_adaptive_mpc])
def test_fallback_chain_shifted_then_dwa_then_stop(make: Any) -> None:
    path = straight(20.0)
    tracker = make({}, context(path))
    loop = _cruise(tracker, path, 30)
    assert loop.velocity[0] > 0.25  # cruising (the adaptive one settles at 0.28 m/s, see docs)
    np_ = int(loop.step(reference(path, stop_at_end=False))[1]["np"])
    tracker.fail_next(1000)
    hint = np.array([0.12, 0.05])
    taken = []
    for _ in range(np_ + 1):
        cmd, info = loop.step(reference(path, stop_at_end=False, command_hint=hint))
        taken.append(info["fallback"])
        assert info["solver_status"] == "error" and info["injected"] == 1
    # the last plan lasts Np - 1 more cycles, then the DWA's command takes over
    assert taken[: np_ - 1] == ["shifted"] * (np_ - 1)
    assert taken[np_ - 1 :] == ["dwa", "dwa"]
    assert info["fallback_cycles"] == np_ + 1
    # the hint is applied within the rate bounds: v falls by at most braking * T per cycle
    speeds = [loop.velocity[0]]
    for _ in range(5):
        cmd, info = loop.step(reference(path, stop_at_end=False, command_hint=hint))
        speeds.append(cmd[0])
    assert speeds[-1] == pytest.approx(0.12)
    # without a hint: a controlled stop within the deceleration limit
    v0 = loop.velocity[0]
    steps = 0
    while loop.velocity[0] > 0.0 or abs(loop.velocity[1]) > 0.0:
        before = loop.velocity.copy()
        cmd, info = loop.step(reference(path, stop_at_end=False))
        assert info["fallback"] == "stop"
        assert before[0] - cmd[0] <= LIMITS.braking * T + 1e-12
        assert abs(cmd[1]) <= abs(before[1])
        steps += 1
        assert steps < 20
    assert steps == int(np.ceil(v0 / (LIMITS.braking * T) - 1e-9))
    # once the solver recovers, the MPC is back in charge
    tracker.fail_next(0)
    _, info = loop.step(reference(path, stop_at_end=False))
    assert info["fallback"] == "none" and info["solver_status"] == "success"


def test_non_finite_observation_stops_without_raising() -> None:
    path = straight()
    tracker = make_mpc({}, context(path))
    # no plan yet and no hint: the stop is the only safe choice
    bad = observe(np.array([np.nan, 0.0, 0.0]), np.array([0.2, 0.1]))
    out = tracker.track(bad, reference(path))
    assert out.info["fallback"] == "stop" and out.info["solver_status"] == "error"
    np.testing.assert_allclose(out.command, [0.15, 0.0])  # braking 0.05, omega 0.1 -> 0
    # with a plan, the shifted plan is used instead
    loop = _cruise(tracker, path, 10)
    out = tracker.track(observe(np.array([np.nan, 0.0, 0.0]), loop.velocity), reference(path))
    assert out.info["fallback"] == "shifted"
    assert np.all(np.isfinite(out.command))


def test_failure_injection_is_seeded() -> None:
    path = s_curve()

    def statuses() -> list[str]:
        tracker = make_mpc({"inject_failure_rate": 0.3}, context(path))
        loop = Loop(tracker, np.array([0.0, 0.0, 1.0]))
        return [str(loop.step(reference(path))[1]["fallback"]) for _ in range(30)]

    first = statuses()
    assert first == statuses()
    assert 3 <= first.count("shifted") <= 20


def test_bicycle_stop_keeps_the_steering_limit() -> None:
    model = Bicycle(limits=LIMITS, wheelbase=0.3, max_steer=0.6)
    tracker = make_mpc({}, context(straight(), model))
    pb = tracker.problem
    k = float(pb.steer_slope or 0.0)
    u = np.array([0.2, 0.45])
    for _ in range(30):
        nxt = stop_command(pb, u)
        assert abs(nxt[1]) <= k * nxt[0] + 1e-12
        assert pb.violation(nxt[None], u) <= 1e-12
        u = nxt
    np.testing.assert_allclose(u, 0.0)


def test_every_logged_solver_status_is_a_member() -> None:
    """``info["solver_status"]`` stays a plain string at the log edge, always a member's value."""
    path = straight()
    tracker = make_mpc({}, context(path))
    pose = np.array([0.0, 0.0, 0.0])
    out = tracker.track(observe(pose, np.zeros(2)), reference(path))
    assert out.info["solver_status"] == "success"
    stop = Reference(path=path, kind="global", version=0, speed=0.0, goal=path.end)
    out = tracker.track(observe(pose, np.zeros(2)), stop)
    assert out.info["solver_status"] == "skipped" and out.info["fallback"] == "stop"
    assert SolveStatus(out.info["solver_status"]) is SolveStatus.SKIPPED
    assert not SolveStatus.SKIPPED.failed
    tracker.fail_next(1)
    out = tracker.track(observe(pose, np.zeros(2)), reference(path))
    assert type(out.info["solver_status"]) is str
    assert SolveStatus(out.info["solver_status"]).failed
