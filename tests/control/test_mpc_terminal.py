"""The horizon-invariant cost: Riccati terminal cost, inputs charged at every stage, and
the deviation hold beyond Nc (control.mpc.terminal, solution.held_inputs)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from hinav.control.mpc.casadi_backend import CasadiBackend
from hinav.control.mpc.osqp_backend import OSQPBackend
from hinav.control.mpc.problem import MPCProblem
from hinav.control.mpc.solution import held_inputs
from hinav.control.mpc.terminal import (
    error_dynamics,
    riccati_value,
    solve_dare,
    terminal_factor,
)
from hinav.core.models import RobotLimits, Unicycle

LIMITS = RobotLimits(max_speed=0.3, max_yaw_rate=1.0, max_accel=0.5, max_yaw_accel=2.0)
Q, R = (0.8, 0.8, 0.8), (0.2, 0.2)


def test_error_dynamics_on_a_straight_by_hand() -> None:
    """omega_r = 0: e_s += T dv, e_l += v_r T e_yaw + v_r T^2/2 domega, e_yaw += T domega."""
    a, b = error_dynamics(0.3, 0.0, 0.1)
    np.testing.assert_allclose(a, [[1, 0, 0], [0, 1, 0.03], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(b, [[0.1, 0], [0, 0.3 * 0.01 / 2], [0, 0.1]], atol=1e-15)


@pytest.mark.parametrize(("v", "w"), [(0.3, 0.0), (0.3, 0.4), (0.05, -0.2), (0.15, 1.0)])
def test_doubling_solves_the_dare_as_scipy_does(v: float, w: float) -> None:
    a, b = error_dynamics(v, w, 0.1)
    q, r = np.diag(Q), np.diag(R)
    p = solve_dare(a, b, q, r)
    np.testing.assert_allclose(p, sla.solve_discrete_are(a, b, q, r), rtol=1e-9, atol=1e-9)
    # and it is the fixed point of the Riccati recursion
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    np.testing.assert_allclose(q + a.T @ p @ a - a.T @ p @ b @ k, p, rtol=1e-9)


def test_terminal_factor_is_p_minus_q_turned_into_the_world_frame() -> None:
    yaw = 0.7
    m = terminal_factor(yaw, 0.25, 0.1, 0.1, Q, R)
    p = riccati_value(0.25, 0.1, 0.1, Q, R)
    g = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    np.testing.assert_allclose(m.T @ m, g @ (p - np.diag(Q)) @ g.T, atol=1e-12)
    with pytest.raises(ValueError, match="equal x and y"):
        terminal_factor(0.0, 0.3, 0.0, 0.1, (1.0, 0.5, 0.8), R)


def _straight(n: int, v: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    s = v * 0.1 * np.arange(1, n + 1)
    return np.stack([s, np.zeros(n), np.zeros(n)], 1), np.tile([v, 0.0], (n, 1))


def _first_input(backend: type, terminal: str, n: int) -> np.ndarray:
    pb = MPCProblem(
        model=Unicycle(limits=LIMITS),
        np_min=n,
        np_max=n,
        horizon_ratio=1.0,
        input_stages="prediction",
        terminal_cost=terminal,
    )
    x_ref, u_ref = _straight(n)
    sol = backend(pb).solve(np.array([0.0, 0.02, 0.03]), x_ref, u_ref, np.array([0.2, 0.0]))
    assert sol.ok
    return np.asarray(sol.u[0])


@pytest.mark.parametrize("backend", [CasadiBackend, OSQPBackend])
def test_with_the_riccati_terminal_cost_the_optimum_does_not_move_with_np(
    backend: type,
) -> None:
    """2 cm off a straight, 0.03 rad heading error, no bound active: the linearisation holds,
    so with the LQR value as terminal cost Np = 5 and Np = 30 give the same first input (the
    trade-off between Q and R is the same); with eq. 19's plain sum the turn back to the
    path grows by more than half as the horizon grows."""
    short, long_ = _first_input(backend, "riccati", 5), _first_input(backend, "riccati", 30)
    np.testing.assert_allclose(short, long_, atol=2e-3)
    plain_short, plain_long = _first_input(backend, "none", 5), _first_input(backend, "none", 30)
    assert abs(plain_long[1] - plain_short[1]) > 0.02
    assert abs(long_[1] - short[1]) < 0.1 * abs(plain_long[1] - plain_short[1])


def test_terminal_cost_enters_the_reported_cost() -> None:
    pb = MPCProblem(model=Unicycle(limits=LIMITS), np_min=5, np_max=5, terminal_cost="riccati")
    x_ref, u_ref = _straight(5)
    states = np.vstack([[0, 0, 0], x_ref])
    states[-1, 1] += 0.1  # only the last state is off, 0.1 m to the side
    u = np.tile([0.2, 0.0], (2, 1))
    m = pb.terminal_matrix(x_ref, u_ref)
    assert m is not None
    p = riccati_value(0.2, 0.0, 0.1, Q, R)
    assert pb.cost(states, u, x_ref, u_ref, m) == pytest.approx(0.01 * p[1, 1])  # Q + (P - Q)
    with pytest.raises(ValueError, match="terminal_cost"):
        MPCProblem(model=Unicycle(), terminal_cost="lqr")


def test_deviation_hold_follows_the_reference_inputs_beyond_nc() -> None:
    u = np.array([[0.2, 0.1], [0.25, 0.3]])
    ref = np.array([[0.2, 0.0], [0.2, 0.2], [0.3, 0.5], [0.1, -0.4]])
    held = held_inputs(u, 4, ref, "deviation")
    # beyond Nc = 2: u_1 + (u_r,i - u_r,1) = (0.25, 0.3) + ((0.3, 0.5) - (0.2, 0.2)), ...
    np.testing.assert_allclose(held, [[0.2, 0.1], [0.25, 0.3], [0.35, 0.6], [0.15, -0.3]])
    np.testing.assert_allclose(held_inputs(u, 4, ref, "input"), [u[0], u[1], u[1], u[1]])


def _arc_problem(hold: str) -> tuple[MPCProblem, np.ndarray, np.ndarray]:
    """A left arc that turns into a right one at stage 10 of 20 (0.2 m/s, 0.2 rad/s)."""
    n, v, w = 20, 0.2, 0.2
    yaw = np.concatenate([w * 0.1 * np.arange(1, 11), 0.2 - w * 0.1 * np.arange(1, 11)])
    x, y, heading = [0.0], [0.0], 0.0
    for i in range(n):
        heading_next = yaw[i]
        mid = 0.5 * (heading + heading_next)
        x.append(x[-1] + v * 0.1 * np.cos(mid))
        y.append(y[-1] + v * 0.1 * np.sin(mid))
        heading = heading_next
    x_ref = np.stack([x[1:], y[1:], yaw], 1)
    u_ref = np.tile([v, w], (n, 1))
    u_ref[10:, 1] = -w
    pb = MPCProblem(
        model=Unicycle(limits=LIMITS),
        np_min=n,
        np_max=n,
        horizon_ratio=0.4,
        input_stages="prediction",
        terminal_cost="riccati",
        hold=hold,
    )
    return pb, x_ref, u_ref


def test_deviation_hold_tracks_a_reversing_bend_that_a_held_input_cannot() -> None:
    """Nc = 8 of Np = 20 on an S: holding the last input drives the tail straight on through
    the reversal, so the optimum pays for it; holding its deviation follows the reference,
    and both backends agree on it."""
    costs = {}
    for hold in ("input", "deviation"):
        pb, x_ref, u_ref = _arc_problem(hold)
        sols = [
            b(pb).solve(np.zeros(3), x_ref, u_ref, u_ref[0]) for b in (CasadiBackend, OSQPBackend)
        ]
        assert all(s.ok for s in sols)
        np.testing.assert_allclose(sols[0].u[0], sols[1].u[0], atol=5e-3)
        costs[hold] = sols[0].cost
        if hold == "deviation":
            np.testing.assert_allclose(sols[0].inputs()[-1], u_ref[-1], atol=0.02)
    assert costs["deviation"] < 0.2 * costs["input"]
    with pytest.raises(ValueError, match="hold"):
        MPCProblem(model=Unicycle(), hold="last")
