"""The MPC problem description: bounds, projection, heading unwrapping, cost (eqs. 19-21)."""

from __future__ import annotations

import numpy as np
import pytest

from hinav.control.mpc.problem import MPCProblem, hold_inputs, unwrap_headings
from hinav.control.mpc.problem import SolveStatus as MPCSolveStatus
from hinav.core.geometry import wrap_angle
from hinav.core.models import Bicycle, RobotLimits, Unicycle
from hinav.interfaces.control import SolveStatus

LIMITS = RobotLimits(max_speed=0.3, max_yaw_rate=1.0, max_accel=0.5, max_decel=0.8)


def test_bounds_come_from_the_limits_and_the_period() -> None:
    pb = MPCProblem(model=Unicycle(limits=LIMITS), period=0.1)
    np.testing.assert_allclose(pb.u_lower, [0.0, -1.0])
    np.testing.assert_allclose(pb.u_upper, [0.3, 1.0])
    # dv in [-braking T, max_accel T], domega within +-max_yaw_accel T
    np.testing.assert_allclose(pb.du_lower, [-0.08, -0.2])
    np.testing.assert_allclose(pb.du_upper, [0.05, 0.2])
    assert pb.steer_slope is None
    np.testing.assert_allclose(pb.q_matrix, 0.8 * np.eye(3))
    np.testing.assert_allclose(pb.r_matrix, 0.2 * np.eye(2))


def test_reversing_robot_gets_symmetric_conservative_rate_bounds() -> None:
    limits = RobotLimits(min_speed=-0.2, max_accel=0.5, max_decel=0.8)
    pb = MPCProblem(model=Unicycle(limits=limits))
    np.testing.assert_allclose(pb.du_lower[0], -0.05)
    np.testing.assert_allclose(pb.du_upper[0], 0.05)


def test_bicycle_steering_limit_is_linear_and_forward_only() -> None:
    model = Bicycle(limits=RobotLimits(min_speed=-0.2), wheelbase=0.3, max_steer=0.6)
    pb = MPCProblem(model=model)
    assert pb.steer_slope == pytest.approx(np.tan(0.6) / 0.3)
    assert pb.u_lower[0] == 0.0  # the MPC drives a bicycle forward only
    v = np.array([0.0, 0.1, 0.3])
    np.testing.assert_allclose(pb.yaw_rate_bound(v), model.yaw_rate_limit(v))


def test_horizons_and_control_horizon() -> None:
    pb = MPCProblem(model=Unicycle())
    assert pb.horizons == tuple(range(5, 21))
    assert [pb.control_horizon(n) for n in (5, 10, 20)] == [2, 4, 8]
    fixed = MPCProblem(model=Unicycle(), np_min=10, np_max=10, horizon_ratio=1.0)
    assert fixed.horizons == (10,)
    assert fixed.control_horizon(10) == 10


@pytest.mark.parametrize(
    "kwargs",
    [
        {"period": 0.0},
        {"np_min": 6, "np_max": 5},
        {"horizon_ratio": 0.0},
        {"horizon_ratio": 1.5},
        {"input_weights": (0.2, 0.0)},
        {"state_weights": (0.8, -1.0, 0.8)},
    ],
)
def test_invalid_problems_are_rejected(kwargs: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        MPCProblem(model=Unicycle(), **kwargs)  # type: ignore[arg-type]


def test_hold_inputs_repeats_the_last_control() -> None:
    u = np.array([[0.1, 0.0], [0.2, 0.3]])
    np.testing.assert_allclose(hold_inputs(u, 4), [[0.1, 0.0], [0.2, 0.3], [0.2, 0.3], [0.2, 0.3]])
    np.testing.assert_allclose(hold_inputs(u, 1), [[0.1, 0.0]])


def test_unwrap_headings_near_pi() -> None:
    yaw = -np.pi + 0.05  # robot just across the +-pi seam
    headings = wrap_angle(np.array([np.pi - 0.05, np.pi - 0.02, -np.pi + 0.01, -np.pi + 0.04]))
    out = unwrap_headings(yaw, headings)
    # the plain difference is the wrapped error, and the sequence is continuous
    np.testing.assert_allclose(yaw - out[0], wrap_angle(yaw - headings[0]))
    np.testing.assert_allclose(np.diff(out), [0.03, 0.03, 0.03], atol=1e-12)
    np.testing.assert_allclose(wrap_angle(out), headings, atol=1e-12)


def test_project_inputs_makes_random_sequences_feasible() -> None:
    rng = np.random.default_rng(3)
    for model in (Unicycle(limits=LIMITS), Bicycle(limits=LIMITS)):
        pb = MPCProblem(model=model)
        for _ in range(200):
            u = rng.uniform([-0.5, -2.0], [0.6, 2.0], size=(8, 2))
            prev = rng.uniform([-0.1, -1.5], [0.4, 1.5])
            out = pb.project_inputs(u, prev)
            assert pb.violation(out, prev) <= 1e-12
        feasible = pb.project_inputs(np.tile([0.2, 0.1], (5, 1)), np.array([0.2, 0.1]))
        np.testing.assert_allclose(feasible, np.tile([0.2, 0.1], (5, 1)))


def test_violation_measures_each_bound() -> None:
    pb = MPCProblem(model=Unicycle(limits=LIMITS))
    prev = np.array([0.1, 0.0])
    assert pb.violation(np.array([[0.15, 0.1]]), prev) == 0.0
    assert pb.violation(np.array([[0.2, 0.0]]), prev) == pytest.approx(0.05)  # dv = 0.1 > 0.05
    assert pb.violation(np.array([[0.1, 0.5]]), prev) == pytest.approx(0.3)  # domega 0.5 > 0.2
    assert pb.violation(np.array([[np.nan, 0.0]]), prev) == np.inf


def test_cost_is_eq_19_by_hand() -> None:
    pb = MPCProblem(model=Unicycle(), state_weights=(1.0, 2.0, 3.0), input_weights=(0.5, 0.25))
    states = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 0.0, 0.0]])
    x_ref = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.5]])
    u = np.array([[0.3, 0.1]])
    u_ref = np.array([[0.1, 0.1], [0.0, 0.0]])
    # stage 1: 2*1 + 3*1 = 5; stage 2: 3*0.25 = 0.75; input: 0.5*0.04 = 0.02 (Nc = 1 only)
    assert pb.cost(states, u, x_ref, u_ref) == pytest.approx(5.77)


def test_stage_charged_input_cost_and_terminal_weight_by_hand() -> None:
    """``input_stages: prediction`` charges the held input at every stage; the terminal
    weight adds ``w |e_Np|^2_Q``."""
    pb = MPCProblem(
        model=Unicycle(),
        state_weights=(1.0, 2.0, 3.0),
        input_weights=(0.5, 0.25),
        input_stages="prediction",
        terminal_weight=2.0,
    )
    states = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 0.0, 0.0]])
    x_ref = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.5]])
    u = np.array([[0.3, 0.1]])  # Nc = 1: held at stage 1 too
    u_ref = np.array([[0.1, 0.1], [0.0, 0.0]])
    # states 5 + 0.75 (as eq. 19) + terminal 2 * 0.75; inputs 0.5*0.04 + (0.5*0.09 + 0.25*0.01)
    assert pb.cost(states, u, x_ref, u_ref) == pytest.approx(5.75 + 1.5 + 0.02 + 0.0475)
    with pytest.raises(ValueError, match="input_stages"):
        MPCProblem(model=Unicycle(), input_stages="all")
    with pytest.raises(ValueError, match="terminal_weight"):
        MPCProblem(model=Unicycle(), terminal_weight=-1.0)


def test_predict_holds_the_last_input() -> None:
    pb = MPCProblem(model=Unicycle(), period=0.1)
    states = pb.predict(np.zeros(3), np.array([[0.2, 0.0], [0.3, 0.0]]), 4)
    assert states.shape == (5, 3)
    np.testing.assert_allclose(states[:, 0], [0.0, 0.02, 0.05, 0.08, 0.11])


def test_solve_status_lists_every_logged_value_and_which_ones_failed() -> None:
    assert MPCSolveStatus is SolveStatus  # the old import path still works
    assert SolveStatus("skipped") is SolveStatus.SKIPPED
    assert {s.value for s in SolveStatus.failures()} == {
        "error",
        "max_iter",
        "infeasible",
        "deadline",
        "nonfinite",
    }
    assert all(s.failed == (s in SolveStatus.failures()) for s in SolveStatus)
    assert SolveStatus.SUCCESS.ok and not SolveStatus.SUCCESS.failed
    assert not SolveStatus.SKIPPED.ok and not SolveStatus.SKIPPED.failed


@pytest.mark.parametrize("model", [Unicycle(limits=LIMITS), Bicycle(limits=LIMITS)])
def test_named_functions_are_the_problem(model: Unicycle) -> None:
    """The CasADi functions the backends transcribe agree with the numeric description."""
    pb = MPCProblem(model=model, state_weights=(0.8, 0.5, 0.3), input_weights=(0.2, 0.1))
    fn = pb.functions
    assert pb.functions is fn  # built once
    names = {"dynamics", "state_cost", "input_cost", "input_box", "rate"}
    got = {fn.dynamics, fn.state_cost, fn.input_cost, fn.input_box.function, fn.rate.function}
    assert {f.name() for f in got} == names
    rng = np.random.default_rng(4)
    np_, nc = 8, 3
    u = rng.uniform([0.0, -1.0], [0.3, 1.0], size=(nc, 2))
    state = rng.normal(size=3)
    states = pb.predict(state, u, np_)
    held = hold_inputs(u, np_)
    for i in range(np_):  # dynamics is the model's exact-arc step
        step = np.asarray(fn.dynamics(states[i], held[i])).reshape(-1)
        np.testing.assert_allclose(step, states[i + 1], rtol=0, atol=1e-12)
    x_ref = states[1:] + rng.normal(0.0, 0.1, size=(np_, 3))
    u_ref = rng.uniform([0.0, -1.0], [0.3, 1.0], size=(np_, 2))
    total = 0.0
    for i in range(np_):
        l_i, r_i = fn.state_cost(states[i + 1], x_ref[i])
        assert float(l_i) == pytest.approx(float(np.sum(np.asarray(r_i) ** 2)), rel=1e-12)
        total += float(l_i)
    for i in range(nc):
        l_i, r_i = fn.input_cost(u[i], u_ref[i])
        assert float(l_i) == pytest.approx(float(np.sum(np.asarray(r_i) ** 2)), rel=1e-12)
        total += float(l_i)
    assert pb.cost(states, u, x_ref, u_ref) == pytest.approx(total, rel=1e-12)
    # constraints: within bounds exactly when the numeric violation is zero
    prev = pb.feasible_input(np.array([0.1, 0.0]))
    ok = pb.project_inputs(u, prev)
    rows = [np.asarray(fn.input_box.function(ok[0])).reshape(-1)]
    rows.append(np.asarray(fn.rate.function(ok[0], prev)).reshape(-1))
    lows, highs = [fn.input_box.lower, fn.rate.lower], [fn.input_box.upper, fn.rate.upper]
    if fn.steering is not None:
        assert fn.steering.function.name() == "steering"
        rows.append(np.asarray(fn.steering.function(ok[0])).reshape(-1))
        lows.append(fn.steering.lower)
        highs.append(fn.steering.upper)
    else:
        assert pb.steer_slope is None
    for value, lo, hi in zip(rows, lows, highs, strict=True):
        assert np.all(value >= lo - 1e-12) and np.all(value <= hi + 1e-12)
    bad = np.array([pb.u_upper[0] + 0.1, 0.0])
    assert np.any(np.asarray(fn.input_box.function(bad)).reshape(-1) > fn.input_box.upper)
