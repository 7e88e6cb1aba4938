"""Fault injection: each fault does what it says, is seeded, and the stack stops safely."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hinav.config import validate
from hinav.core.geometry import to_body
from hinav.errors import InputError
from hinav.scenario.faults import FaultsConfig
from hinav.scenario.spec import ScenarioSpec, build_scenario
from hinav.sim.episode import run_episode
from hinav.sim.faults import FaultInjector
from hinav.sim.simulator import FAULT_STATUSES, Simulator, Status


def spec(faults: dict[str, Any] | None = None, **over: Any) -> ScenarioSpec:
    data: dict[str, Any] = {
        "name": "faults",
        "start": [0.0, 0.0, 0.0],
        "goal": [6.0, 0.0],
        "global_path": {"points": [[0.0, 0.0], [6.0, 0.0]]},
        "world": {
            "bounds": [-1.0, -3.0, 8.0, 3.0],
            "obstacles": [
                {"box": {"center": [3.0, 1.5], "size": [4.0, 0.4]}},
                {"box": {"center": [3.0, -1.5], "size": [4.0, 0.4]}},
            ],
        },
        "sim": {"max_time": 60.0},
        "faults": faults or {},
    }
    data.update(over)
    return validate(ScenarioSpec, data)


def sim_of(faults: dict[str, Any] | None = None, seed: int = 0, **over: Any) -> Simulator:
    sim = Simulator(build_scenario(spec(faults, **over)))
    sim.reset(seed=seed)
    return sim


def drive(sim: Simulator, steps: int, cmd: tuple[float, float] = (0.3, 0.0)) -> list[Any]:
    out = []
    for _ in range(steps):
        obs, *_ = sim.step(np.array(cmd))
        out.append(obs)
    return out


# ============================================================================ no faults


def test_without_faults_the_injector_changes_nothing() -> None:
    assert not FaultsConfig().active
    clean = sim_of()
    obs_a = drive(clean, 20)
    other = Simulator(build_scenario(spec(sensor={"lidar": {"noise_std": 0.0}})))
    other.reset(seed=0)
    obs_b = drive(other, 20)
    for a, b in zip(obs_a, obs_b, strict=True):
        np.testing.assert_array_equal(a.pose, b.pose)
        np.testing.assert_array_equal(a.scan.ranges, b.scan.ranges)
    assert clean.faults.cycle_info() == {}


def test_faults_do_not_shift_the_lidar_noise_stream() -> None:
    noisy = {"sensor": {"lidar": {"noise_std": 0.02}}}
    plain = sim_of(**noisy)
    faulty = sim_of({"actuation": {"slip": 0.3}, "mpc": {"failure_rate": 0.5}}, **noisy)
    a, b = drive(plain, 1, (0.0, 0.0)), drive(faulty, 1, (0.0, 0.0))
    np.testing.assert_array_equal(a[0].scan.ranges, b[0].scan.ranges)


def test_the_same_seed_gives_the_same_faults() -> None:
    faults = {
        "lidar": {"noise_std": 0.02, "beam_dropout": 0.1, "spurious": 0.02, "scan_dropout": 0.2},
        "pose": {"noise_std": 0.02, "jump_probability": 0.05},
        "actuation": {"slip": 0.3},
    }
    a, b, c = sim_of(faults, 5), sim_of(faults, 5), sim_of(faults, 6)
    oa, ob, oc = drive(a, 15), drive(b, 15), drive(c, 15)
    for x, y in zip(oa, ob, strict=True):
        np.testing.assert_array_equal(x.pose, y.pose)
        np.testing.assert_array_equal(x.scan.ranges, y.scan.ranges)
    assert any(not np.array_equal(x.pose, z.pose) for x, z in zip(oa, oc, strict=True))


# ============================================================================ lidar


def test_beam_dropout_marks_beams_invalid_at_the_rate() -> None:
    obs = drive(sim_of({"lidar": {"beam_dropout": 0.25}}), 40)
    share = np.mean([np.isnan(o.scan.ranges).mean() for o in obs])
    assert share == pytest.approx(0.25, abs=0.03)
    assert not any(np.isnan(o.scan.points()).any() for o in obs)  # nan beams give no points


def test_spurious_points_are_phantom_returns() -> None:
    clean = drive(sim_of(), 10)
    ghost = drive(sim_of({"lidar": {"spurious": 0.05}}), 10)
    extra = [np.count_nonzero(np.isfinite(g.scan.ranges) & ~np.isfinite(c.scan.ranges))
             for g, c in zip(ghost, clean, strict=True)]  # fmt: skip
    assert sum(extra) > 0


def test_a_dropped_scan_is_the_last_one_again() -> None:
    sim = sim_of({"lidar": {"scan_dropout": 0.5}})
    obs = drive(sim, 30)
    stale = [o for o in obs if o.scan.time < o.time - 1e-9]
    assert 5 < len(stale) < 25
    fresh = {round(o.time, 6): o.scan for o in obs if o.scan.time == o.time}
    for o in stale:  # the scan of an earlier cycle, the very same one (or the first)
        t = round(o.scan.time, 6)
        assert t == 0.0 or o.scan is fresh[t]


def test_an_outage_delivers_no_new_scan() -> None:
    obs = drive(sim_of({"lidar": {"outages": [[1.0, 2.0]]}}), 30)
    during = [o for o in obs if 1.0 <= o.time < 2.0 - 1e-9]
    assert during and all(o.scan.time < 1.0 for o in during)
    after = [o for o in obs if o.time >= 2.0]
    assert all(o.scan.time == o.time for o in after)


def test_extra_range_noise_has_its_std() -> None:
    clean = drive(sim_of(), 20, (0.0, 0.0))
    noisy = drive(sim_of({"lidar": {"noise_std": 0.03}}), 20, (0.0, 0.0))
    diffs = np.concatenate(
        [
            n.scan.ranges[np.isfinite(c.scan.ranges)] - c.scan.ranges[np.isfinite(c.scan.ranges)]
            for n, c in zip(noisy, clean, strict=True)
        ]
    )
    assert np.std(diffs) == pytest.approx(0.03, rel=0.1)


# ============================================================================ pose


def test_pose_noise_moves_the_scan_with_the_estimate() -> None:
    """The scan is expressed in the estimate's frame: seen from the robot, it is unchanged."""
    clean = drive(sim_of(), 10)
    noisy = drive(sim_of({"pose": {"noise_std": 0.05, "yaw_noise_std": 0.05}}), 10)
    for c, n in zip(clean, noisy, strict=True):
        assert not np.array_equal(c.pose, n.pose)
        np.testing.assert_allclose(
            to_body(n.scan.points(), n.pose), to_body(c.scan.points(), c.pose), atol=1e-9
        )


def test_a_pose_jump_stays() -> None:
    sim = sim_of({"pose": {"jump_at": [1.0], "jump_size": 0.7}})
    obs = drive(sim, 30)
    off = [float(np.hypot(*(o.pose[:2] - sim_truth[:2]))) for o, sim_truth in _truths(obs, sim)]
    assert all(d < 1e-9 for d, o in zip(off, obs, strict=True) if o.time < 1.0 - 1e-9)
    assert all(d == pytest.approx(0.7) for d, o in zip(off, obs, strict=True) if o.time >= 1.0)


def _truths(obs: list[Any], sim: Simulator) -> list[tuple[Any, np.ndarray]]:
    """Each observation with the true pose, re-simulated without pose faults."""
    twin = Simulator(build_scenario(spec()))
    twin.reset(seed=0)
    return [(o, twin.step(np.array([0.3, 0.0]))[0].pose) for o in obs]


def test_a_nan_pose_lasts_its_duration() -> None:
    obs = drive(sim_of({"pose": {"nan_at": [1.0], "nan_duration": 0.35}}), 30)
    nan_times = [round(o.time, 6) for o in obs if np.isnan(o.pose).any()]
    assert nan_times == [1.0, 1.1, 1.2, 1.3]


# ============================================================================ drive


def test_an_actuation_delay_postpones_the_command() -> None:
    sim = sim_of({"actuation": {"delay": 0.3}})
    speeds = [float(o.velocity[0]) for o in drive(sim, 6)]
    assert speeds[:2] == [0.0, 0.0]  # 0.1 and 0.2 s: nothing yet
    assert speeds[3] > 0.0


def test_saturation_caps_the_drive() -> None:
    sim = sim_of({"actuation": {"speed_scale": 0.5, "yaw_rate_scale": 0.2, "saturation_from": 1.0}})
    obs = drive(sim, 30, (0.3, 1.0))
    before = [o for o in obs if o.time <= 1.0]
    after = [o for o in obs if o.time > 1.5]
    assert max(o.velocity[0] for o in before) > 0.2
    assert all(o.velocity[0] <= 0.15 + 1e-12 and abs(o.velocity[1]) <= 0.2 + 1e-12 for o in after)


def test_slip_moves_the_body_less_than_the_wheels() -> None:
    sim = sim_of({"actuation": {"slip": 0.5}})
    drive(sim, 50)
    wheels = 0.3 * 5.0 - 0.09  # the odometry's distance (0.6 s ramp)
    assert sim.velocity[0] == pytest.approx(0.3)  # odometry reports the wheels
    assert sim.pose[0] == pytest.approx(0.75 * wheels, rel=0.1)  # mean slip 25 %


# ============================================================================ MPC, obstacles


def test_mpc_faults_come_at_their_rate() -> None:
    inj = FaultInjector(
        validate(FaultsConfig, {"mpc": {"failure_rate": 0.2, "deadline_miss_rate": 0.1}}),
        build_scenario(spec()).robot,
        0.1,
    )
    inj.reset(1)
    n = sum(inj.tracker_failures(0.1 * k) for k in range(4000))
    assert n / 4000 == pytest.approx(1 - 0.8 * 0.9, abs=0.02)


def test_an_obstacle_appears_in_front_and_vanishes() -> None:
    sim = sim_of({"obstacles": [{"time": 1.0, "distance": 0.5, "radius": 0.2, "duration": 1.0}]})
    obs = drive(sim, 30, (0.0, 0.0))
    ahead = [float(o.scan.ranges[np.argmin(np.abs(o.scan.angles))]) for o in obs]
    times = [o.time for o in obs]
    for t, r in zip(times, ahead, strict=True):
        if 1.0 + 1e-9 < t < 2.0 - 1e-9:  # placed at the start of the period at 1.0 s
            assert r == pytest.approx(0.15 + 0.5, abs=1e-6)  # footprint front + distance
        else:
            assert r > 1.0


def test_an_obstacle_is_never_put_on_the_robot() -> None:
    sim = sim_of({"obstacles": [{"time": 0.5, "distance": 0.01, "lateral": -0.2}]})
    drive(sim, 20, (0.0, 0.0))
    assert sim.status is Status.RUNNING


def test_faults_schema_names_the_field() -> None:
    cases = [
        ({"lidar": {"outages": [[2.0, 1.0]]}}, r"faults\.lidar"),
        ({"obstacles": [{"distance": 0.5}]}, r"faults\.obstacles\[0\]"),
        ({"actuation": {"slip": 1.0}}, r"faults\.actuation\.slip"),
        ({"pose": {"noise": 0.1}}, r"faults\.pose\.noise: unknown key"),
        ({"mpc": {"failure_rate": 1.5}}, r"faults\.mpc\.failure_rate"),
    ]
    for faults, field in cases:
        with pytest.raises(InputError, match=field):
            spec(faults)


# ============================================================================ closed loop

EXPECTED = [
    ({"lidar": {"outages": [[4.0, 6.0]]}}, "sensor_fault"),
    ({"pose": {"nan_at": [4.0]}}, "localization_fault"),
    ({"pose": {"jump_at": [4.0], "jump_size": 0.8}}, "localization_fault"),
    ({"actuation": {"speed_scale": 0.4, "saturation_from": 4.0}}, "actuation_fault"),
    ({"mpc": {"failure_rate": 1.0}}, "controller_fault"),
]


@pytest.mark.parametrize(("faults", "status"), EXPECTED)
def test_a_detected_fault_ends_the_episode_with_its_status_safely(
    faults: dict[str, Any], status: str
) -> None:
    result = run_episode(build_scenario(spec(faults)), seed=2)
    assert result.status == status, result.metrics
    assert Status(status) in FAULT_STATUSES
    assert result.metrics["min_clearance_m"] > 0.0
    assert result.metrics["end_reason"]
    assert result.log.meta["faults"]


RIDDEN = [
    {"lidar": {"noise_std": 0.01, "beam_dropout": 0.05, "scan_dropout": 0.1, "spurious": 0.005}},
    {"pose": {"noise_std": 0.01, "yaw_noise_std": 0.01, "jump_at": [5.0], "jump_size": 0.1}},
    {"actuation": {"delay": 0.1, "slip": 0.2}},
    {"mpc": {"failure_rate": 0.3, "deadline_miss_rate": 0.1}},
    {"obstacles": [{"time": 6.0, "distance": 0.4, "duration": 4.0}]},
]


@pytest.mark.parametrize("faults", RIDDEN)
def test_mild_faults_are_ridden_through_without_collision(faults: dict[str, Any]) -> None:
    result = run_episode(build_scenario(spec(faults)), seed=3)
    assert result.status in ("succeeded", "stuck"), result.metrics
    assert result.metrics["min_clearance_m"] > 0.0
    cols = result.log.columns
    assert "fault_scan" in cols and "est_x" in cols
