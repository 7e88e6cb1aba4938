"""The simulator under random commands (and faults): no teleporting, nothing non-finite,
yaw wrapped, velocities within the limits (hypothesis)."""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hinav.config import validate
from hinav.scenario.spec import ScenarioSpec, build_scenario
from hinav.sim.simulator import Simulator, Status

COMMANDS = st.lists(
    st.tuples(
        st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False),
        st.floats(-20.0, 20.0, allow_nan=False, allow_infinity=False),
    ),
    min_size=1,
    max_size=40,
)
ROBOTS = st.sampled_from(
    [
        {"model": "unicycle", "max_speed": 0.3},
        {"model": "unicycle", "max_speed": 1.5, "min_speed": -0.5, "max_accel": 3.0},
        {"model": "bicycle", "max_speed": 0.8, "wheelbase": 0.4, "max_steer": 0.5},
        {"footprint": [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]], "max_yaw_rate": 3.0},
    ]
)
FAULTS = st.sampled_from(
    [
        {},
        {"actuation": {"delay": 0.15, "slip": 0.5}},
        {"actuation": {"speed_scale": 0.5, "yaw_rate_scale": 0.3}},
        {"pose": {"noise_std": 0.05, "jump_probability": 0.1}},
    ]
)


def simulator(robot: dict[str, Any], faults: dict[str, Any]) -> Simulator:
    spec = validate(
        ScenarioSpec,
        {
            "robot": robot,
            "start": [0.0, 0.0, 0.0],
            "goal": [90.0, 0.0],
            "world": {"bounds": [-100.0, -100.0, 100.0, 100.0]},
            "sim": {"dt": 0.02, "control_period": 0.1, "max_time": 100.0},
            "faults": faults,
        },
    )
    return Simulator(build_scenario(spec))


@settings(max_examples=60, deadline=None, database=None)
@given(robot=ROBOTS, faults=FAULTS, commands=COMMANDS, seed=st.integers(0, 2**31))
def test_random_commands_move_the_robot_physically(
    robot: dict[str, Any], faults: dict[str, Any], commands: list[tuple[float, float]], seed: int
) -> None:
    sim = simulator(robot, faults)
    sim.reset(seed=seed)
    lim = sim.robot.limits
    v_max = max(lim.max_speed, -lim.min_speed)
    period = sim.settings.control_period
    for cmd in commands:
        before, t0 = sim.pose.copy(), sim.time
        sim.step(np.array(cmd))
        moved = float(np.hypot(*(sim.pose[:2] - before[:2])))
        assert moved <= v_max * (sim.time - t0) + 1e-9  # no teleporting
        assert sim.time - t0 <= period + 1e-9
        assert np.all(np.isfinite(sim.pose)) and np.all(np.isfinite(sim.velocity))
        assert -np.pi < sim.pose[2] <= np.pi
        assert lim.min_speed - 1e-12 <= sim.velocity[0] <= lim.max_speed + 1e-12
        assert abs(sim.velocity[1]) <= lim.max_yaw_rate + 1e-12
        if sim.status is not Status.RUNNING:
            break
