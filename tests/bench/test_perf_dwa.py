"""``dwa_cycle_pythonrobotics``: the demo's algorithm batch-first against its scalar form."""

from __future__ import annotations

import math

import numpy as np

from hinav.bench.perf_dwa import (
    DEMO_GOAL,
    DEMO_OBSTACLES,
    DEMO_POSE,
    DEMO_VELOCITY,
    DemoConfig,
    demo_controls,
    demo_cycle,
    demo_records,
    demo_rollouts,
    reference_demo_cycle,
)
from hinav.bench.perf_dwa import demo_samples as samples

CFG = DemoConfig()


def test_perf_record_pythonrobotics_exists_and_both_choose_the_same() -> None:
    (rec,) = demo_records(repeats=5)
    assert rec["name"] == "dwa_cycle_pythonrobotics"
    assert {"median_ms", "p99_ms", "reference_median_ms", "ratio", "same_choice"} <= rec.keys()
    assert rec["same_choice"] is True
    assert rec["command"] == rec["reference_command"]
    assert rec["samples"] == [5, 80, 30]  # 0.04 m/s x 8 deg/s of window from rest, 3 s
    assert rec["hinav_cost_expressible"] is False
    assert len(rec["hinav_command"]) == 2


def test_perf_demo_window_and_horizon() -> None:
    v, w = samples(DEMO_VELOCITY, CFG)
    dv, dw = CFG.max_accel * CFG.dt, CFG.max_yaw_accel * CFG.dt  # 0.02 m/s, 4 deg/s
    assert v[0] == -dv and v[-1] < dv  # [v - a dt, v + a dt) from rest
    assert w[0] == -dw and w[-1] < dw
    np.testing.assert_allclose(np.diff(w), math.radians(0.1))
    # steps of 0.1 s while the accumulated time <= 3 s: 30 (0.1 summed 30 times > 3)
    assert CFG.steps == 30


def test_perf_demo_rollouts_are_the_step_by_step_floats() -> None:
    v = np.array([0.3, -0.2])
    w = np.array([0.5, 0.0, -0.1])
    traj = demo_rollouts(DEMO_POSE, v, w, CFG)
    for k, (vk, wk) in enumerate(demo_controls(v, w)):
        x, y, yaw = DEMO_POSE
        for t in range(1, CFG.steps + 1):
            yaw += wk * CFG.dt
            x += vk * math.cos(yaw) * CFG.dt
            y += vk * math.sin(yaw) * CFG.dt
            assert tuple(traj[k, t]) == (x, y, yaw)


def test_perf_demo_cycle_chooses_as_the_reference_elsewhere() -> None:
    rng = np.random.default_rng(4)
    for _ in range(3):
        pose = np.array([*rng.uniform(-2.0, 8.0, 2), rng.uniform(-3.0, 3.0)])
        velocity = np.array([rng.uniform(-0.5, 1.0), rng.uniform(-0.7, 0.7)])
        got = demo_cycle(pose, velocity, DEMO_GOAL, DEMO_OBSTACLES, CFG)[0]
        np.testing.assert_array_equal(
            got, reference_demo_cycle(pose, velocity, DEMO_GOAL, DEMO_OBSTACLES, CFG)
        )
    # from rest a chosen v ~ 0 turns instead (the demo's stuck rule)
    cmd = reference_demo_cycle(DEMO_POSE, DEMO_VELOCITY, DEMO_GOAL, DEMO_OBSTACLES, CFG)
    assert abs(cmd[0]) > CFG.stuck_speed or cmd[1] == -CFG.max_yaw_accel
