"""``robot.actuation``: the drive's dead time and first-order lag, step response by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hinav.core.drive import Actuation
from hinav.scenario.spec import ScenarioSpec, build_scenario
from hinav.sim.simulator import Simulator


def test_dead_time_then_first_order_lag_by_hand() -> None:
    dt, delay, tau = 0.02, 0.1, 0.2
    act = Actuation(delay, tau, dt)
    alpha = 1.0 - math.exp(-dt / tau)
    step = np.array([0.3, -0.5])
    out = np.array([act(step) for _ in range(30)])
    assert np.all(out[:5] == 0.0)  # 0.1 s = 5 physics steps of dead time
    k = np.arange(1, 26)[:, None]
    np.testing.assert_allclose(out[5:], step * (1.0 - (1.0 - alpha) ** k), rtol=1e-12)
    act.reset()
    assert np.all(act(step) == 0.0)  # nothing in flight after a reset


def test_no_actuation_is_the_exact_plant() -> None:
    act = Actuation(0.0, 0.0, 0.02)
    assert not act.active
    c = np.array([0.2, 0.1])
    assert act(c) is c


def _sim(actuation: dict[str, float]) -> Simulator:
    spec = ScenarioSpec.model_validate(
        {
            "name": "step",
            "robot": {
                "radius": 0.15,
                "max_speed": 1.0,
                "max_accel": 100.0,
                "max_decel": 100.0,
                "max_yaw_accel": 100.0,
                "actuation": actuation,
            },
            "start": [0.0, 0.0, 0.0],
            "goal": [50.0, 0.0],
            "global_path": {"points": [[0.0, 0.0], [50.0, 0.0]]},
            "world": {"bounds": [-5.0, -5.0, 55.0, 5.0]},
            "sim": {"dt": 0.02, "control_period": 0.1, "max_time": 10.0},
        }
    )
    sim = Simulator(build_scenario(spec))
    sim.reset(seed=0)
    return sim


def test_the_simulated_robot_follows_a_step_with_delay_and_lag() -> None:
    """With accelerations far above the step, the measured speed is the filter's output:
    zero for the dead time, then ``c (1 - (1 - a)^k)`` per physics step."""
    sim = _sim({"delay": 0.1, "time_constant": 0.2})
    speeds = []
    for _ in range(6):
        sim.step(np.array([0.5, 0.0]))
        speeds.append(float(sim.velocity[0]))
    alpha = 1.0 - math.exp(-0.02 / 0.2)
    k = 5 * np.arange(1, 7) - 5  # filter steps after the 5-step dead time, per period
    np.testing.assert_allclose(speeds, 0.5 * (1.0 - (1.0 - alpha) ** k), rtol=1e-12)
    exact = _sim({})
    exact.step(np.array([0.5, 0.0]))
    assert float(exact.velocity[0]) == pytest.approx(0.5)


def test_bad_actuation_is_refused_with_its_field() -> None:
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="actuation"):
        _sim({"delay": -0.1})
