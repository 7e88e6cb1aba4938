"""Every MPC backend, on random references: a successful solution respects its input,
steering and rate bounds, and its predicted states are the model's (hypothesis)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hinav.control.mpc.casadi_backend import CasadiBackend
from hinav.control.mpc.osqp_backend import OSQPBackend
from hinav.control.mpc.problem import BackendBase, MPCProblem, SolveStatus
from hinav.core.geometry import wrap_angle
from hinav.core.models import Bicycle, RobotLimits, Unicycle

MODELS = {
    "unicycle": Unicycle(),
    "reversing": Unicycle(limits=RobotLimits(min_speed=-0.2)),
    "bicycle": Bicycle(),
}
BACKENDS: dict[str, Callable[[MPCProblem], BackendBase]] = {
    "casadi": CasadiBackend,
    "osqp": OSQPBackend,
}
_BUILT: dict[tuple[str, str], BackendBase] = {}


def backend(name: str, model: str) -> BackendBase:
    if (name, model) not in _BUILT:
        _BUILT[(name, model)] = BACKENDS[name](MPCProblem(model=MODELS[model], np_max=15))
    return _BUILT[(name, model)]


@st.composite
def references(draw: st.DrawFn) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A random path-like reference (speed, curvature and heading changing along it), a
    perturbed start and a random previous input."""
    np_ = draw(st.integers(5, 15))
    v = np.array(draw(st.lists(st.floats(-0.3, 0.4), min_size=np_, max_size=np_)))
    kappa = np.array(draw(st.lists(st.floats(-3.0, 3.0), min_size=np_, max_size=np_)))
    yaw0 = draw(st.floats(-np.pi, np.pi))
    dt = 0.1
    yaw = yaw0 + np.cumsum(v * kappa * dt)
    x = np.cumsum(v * np.cos(yaw) * dt)
    y = np.cumsum(v * np.sin(yaw) * dt)
    x_ref = np.column_stack([x, y, wrap_angle(yaw)])
    u_ref = np.column_stack([v, v * kappa])
    offset = np.array(draw(st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3)))
    state = np.array([0.0, 0.0, yaw0]) + offset
    prev = np.array([draw(st.floats(-0.5, 0.5)), draw(st.floats(-2.0, 2.0))])
    return np_, state, x_ref, u_ref, prev


@pytest.mark.parametrize("model", sorted(MODELS))
@pytest.mark.parametrize("name", sorted(BACKENDS))
@settings(max_examples=40, deadline=None, database=None)
@given(ref=references())
def test_solutions_stay_within_their_bounds(
    name: str, model: str, ref: tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
) -> None:
    np_, state, x_ref, u_ref, prev = ref
    be = backend(name, model)
    pb = be.problem
    sol = be.solve(state, x_ref, u_ref, prev)
    if sol.status is not SolveStatus.SUCCESS:
        return  # the tracker falls back; only solutions that would be applied must hold
    assert sol.u.shape == (pb.control_horizon(np_), 2)
    assert np.all(np.isfinite(sol.u)) and np.all(np.isfinite(sol.states))
    assert pb.violation(sol.u, prev) <= 1e-7
    np.testing.assert_allclose(sol.states, pb.predict(state, sol.u, np_), atol=1e-9)
