"""Conformance tests of the MPC backends (CasADi NLP and OSQP LTV)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from hinav.control.mpc.casadi_backend import CasadiBackend, CasadiOptions, make_casadi_backend
from hinav.control.mpc.osqp_backend import OSQPBackend, make_osqp_backend
from hinav.control.mpc.problem import MPC_BACKENDS, BackendBase, MPCProblem, SolveStatus
from hinav.core.geometry import wrap_angle
from hinav.core.models import Bicycle, Unicycle
from hinav.errors import InputError

MODELS = {"unicycle": Unicycle(), "bicycle": Bicycle()}
BACKENDS: dict[str, Callable[[MPCProblem], BackendBase]] = {
    "casadi": lambda pb: CasadiBackend(pb),
    "osqp": lambda pb: OSQPBackend(pb),
}
_CACHE: dict[tuple[str, str], BackendBase] = {}


def backend(name: str, model: str) -> BackendBase:
    """Backends over Np 5..20 are built once per (backend, model) for the whole module."""
    key = (name, model)
    if key not in _CACHE:
        _CACHE[key] = BACKENDS[name](MPCProblem(model=MODELS[model]))
    return _CACHE[key]


def arc_reference(
    np_: int, rng: np.random.Generator, period: float = 0.1
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A random arc reference, a perturbed start and a random previous input."""
    v = rng.uniform(0.05, 0.3)
    kappa = rng.uniform(-1.5, 1.5)
    yaw0 = rng.uniform(-np.pi, np.pi)
    t = period * np.arange(1, np_ + 1)
    yaw = yaw0 + v * kappa * t
    if abs(kappa) > 1e-9:
        x = (np.sin(yaw) - np.sin(yaw0)) / kappa
        y = -(np.cos(yaw) - np.cos(yaw0)) / kappa
    else:
        x, y = v * t * np.cos(yaw0), v * t * np.sin(yaw0)
    x_ref = np.column_stack([x, y, wrap_angle(np.asarray(yaw, dtype=float))])
    u_ref = np.tile([v, v * kappa], (np_, 1))
    state = np.array([0.0, 0.0, yaw0]) + rng.normal(0.0, [0.1, 0.1, 0.3])
    prev = np.array([rng.uniform(0.0, 0.3), rng.uniform(-1.0, 1.0)])
    return state, x_ref, u_ref, prev


@pytest.mark.parametrize("model", sorted(MODELS))
@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_solutions_respect_input_and_rate_bounds(name: str, model: str) -> None:
    be = backend(name, model)
    pb = be.problem
    built = be.constructions
    rng = np.random.default_rng(11)
    for _ in range(60):
        np_ = int(rng.integers(5, 21))
        state, x_ref, u_ref, prev = arc_reference(np_, rng)
        sol = be.solve(state, x_ref, u_ref, prev)
        assert sol.status is SolveStatus.SUCCESS, sol.message
        assert sol.u.shape == (pb.control_horizon(np_), 2)
        assert sol.states.shape == (np_ + 1, 3)
        assert pb.violation(sol.u, prev) <= 1e-9
        assert np.isfinite(sol.cost) and sol.iterations >= 0 and sol.solve_ms > 0
        np.testing.assert_allclose(sol.states, pb.predict(state, sol.u, np_))
    assert be.constructions == built == len(pb.horizons)  # Np varied, nothing rebuilt


def test_default_sqp_matches_ipopt_optimum() -> None:
    pb = MPCProblem(model=Unicycle(), np_min=10, np_max=10)
    ipopt = CasadiBackend(pb, CasadiOptions(solver="ipopt", hessian="exact"))
    sqp = backend("casadi", "unicycle")
    rng = np.random.default_rng(5)
    for _ in range(20):
        case = arc_reference(10, rng)
        a, b = sqp.solve(*case), ipopt.solve(*case)
        assert a.ok and b.ok
        assert a.cost <= b.cost * (1 + 1e-3) + 1e-9


def test_fatrop_is_selectable_and_agrees() -> None:
    pb = MPCProblem(model=Bicycle(), np_min=8, np_max=8)
    fatrop = CasadiBackend(pb, CasadiOptions(solver="fatrop"))
    sqp = backend("casadi", "bicycle")
    rng = np.random.default_rng(8)
    for _ in range(5):
        case = arc_reference(8, rng)
        a, b = fatrop.solve(*case), sqp.solve(*case)
        assert a.ok and b.ok
        assert a.cost == pytest.approx(b.cost, rel=1e-3, abs=1e-8)


def test_osqp_ltv_is_close_to_the_nlp_near_the_reference() -> None:
    nlp, qp = backend("casadi", "unicycle"), backend("osqp", "unicycle")
    rng = np.random.default_rng(2)
    excess = []
    for _ in range(30):
        state, x_ref, u_ref, prev = arc_reference(20, rng)
        state = np.array([0.0, 0.0, state[2]]) + rng.normal(0, [0.02, 0.02, 0.05])
        a, b = nlp.solve(state, x_ref, u_ref, prev), qp.solve(state, x_ref, u_ref, prev)
        assert a.ok and b.ok
        excess.append(b.cost / a.cost - 1.0)
    # the linearisation costs little near the reference (measured median ~0.1 %)
    assert float(np.median(excess)) < 0.02
    assert min(excess) > -1e-6  # and the NLP is never beaten: it solves the exact problem


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_heading_error_is_wrapped_across_pi(name: str) -> None:
    be = backend(name, "unicycle")
    np_ = 10
    s = 0.03 * np.arange(1, np_ + 1)
    # driving along -x: reference heading pi, robot yaw just across the seam at -pi + 0.05
    x_ref = np.column_stack([-s, np.zeros(np_), np.full(np_, np.pi)])
    u_ref = np.tile([0.3, 0.0], (np_, 1))
    prev = np.array([0.3, 0.0])
    sol = be.solve(np.array([0.0, 0.0, -np.pi + 0.05]), x_ref, u_ref, prev)
    # the same problem rotated by pi: along +x, yaw 0.05
    rot = be.solve(
        np.array([0.0, 0.0, 0.05]),
        np.column_stack([s, np.zeros(np_), np.zeros(np_)]),
        u_ref,
        prev,
    )
    assert sol.ok and rot.ok
    np.testing.assert_allclose(sol.u, rot.u, atol=1e-6)
    assert sol.u[0, 1] < 0.0  # turns the short way back (-0.05 rad), no spin
    assert sol.cost == pytest.approx(rot.cost, rel=1e-6, abs=1e-10)


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_warm_start_does_not_change_the_optimum(name: str) -> None:
    be = backend(name, "unicycle")
    rng = np.random.default_rng(4)
    state, x_ref, u_ref, prev = arc_reference(12, rng)
    cold = be.solve(state, x_ref, u_ref, prev)
    warm = be.solve(state, x_ref, u_ref, prev, warm_start=cold.u)
    far = be.solve(state, x_ref, u_ref, prev, warm_start=np.tile([0.0, 0.9], (3, 1)))
    assert cold.ok and warm.ok and far.ok
    np.testing.assert_allclose(warm.u, cold.u, atol=1e-4)
    np.testing.assert_allclose(far.u, cold.u, atol=1e-3)


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_non_finite_and_malformed_inputs(name: str) -> None:
    be = backend(name, "unicycle")
    rng = np.random.default_rng(1)
    state, x_ref, u_ref, prev = arc_reference(6, rng)
    bad = x_ref.copy()
    bad[2, 0] = np.nan
    sol = be.solve(state, bad, u_ref, prev)
    assert sol.status is SolveStatus.NONFINITE
    assert sol.status.value == "nonfinite"
    assert be.solve(np.array([np.inf, 0, 0]), x_ref, u_ref, prev).status is SolveStatus.NONFINITE
    with pytest.raises(ValueError, match="Np = 4"):
        be.solve(state, x_ref[:4], u_ref[:4], prev)
    with pytest.raises(ValueError):
        be.solve(state, x_ref, u_ref[:5], prev)


@pytest.mark.parametrize("factory", [make_casadi_backend, make_osqp_backend])
def test_deadline_miss_is_flagged(factory: Callable[..., BackendBase]) -> None:
    pb = MPCProblem(model=Unicycle(), np_min=6, np_max=6)
    be = factory(pb, {}, 1e-6)
    state, x_ref, u_ref, prev = arc_reference(6, np.random.default_rng(0))
    sol = be.solve(state, x_ref, u_ref, prev)
    assert sol.status is SolveStatus.DEADLINE
    assert not sol.ok


@pytest.mark.parametrize("factory", [make_casadi_backend, make_osqp_backend])
def test_a_garbage_collection_inside_a_solve_is_not_a_deadline_miss(
    factory: Callable[..., BackendBase], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full collection that lands inside a solve (when depends on what the process
    allocated before, not on the episode) must not turn the solve into a miss."""
    import gc
    import time

    pb = MPCProblem(model=Unicycle(), np_min=6, np_max=6)
    be = factory(pb, {}, 20.0)
    state, x_ref, u_ref, prev = arc_reference(6, np.random.default_rng(0))
    heap = [[i] for i in range(600_000)]  # a slow full collection
    inner = be._solve
    spent: list[float] = []

    def slow_solve(*args: Any, **kwargs: Any) -> Any:
        t0 = time.thread_time()
        while time.thread_time() - t0 < 0.04:
            gc.collect()
        spent.append(time.thread_time() - t0)
        return inner(*args, **kwargs)

    monkeypatch.setattr(be, "_solve", slow_solve)
    sol = be.solve(state, x_ref, u_ref, prev)
    assert len(heap) > 0 and spent[0] >= 0.04  # more than the 20 ms budget, all collecting
    assert sol.status is SolveStatus.SUCCESS


def test_registry_and_option_validation() -> None:
    assert {"casadi", "osqp"} <= set(MPC_BACKENDS.names())
    pb = MPCProblem(model=Unicycle(), np_min=5, np_max=5)
    with pytest.raises(InputError, match=r"controller\.backend_options\.solvr"):
        MPC_BACKENDS.get("casadi")(pb, {"solvr": "ipopt"}, None)
    with pytest.raises(InputError, match="linearization"):
        MPC_BACKENDS.get("osqp")(pb, {"linearization": "magic"}, None)
    ipopt = MPC_BACKENDS.get("casadi")(pb, {"solver": "ipopt"}, 50.0)
    assert ipopt.constructions == 1


def test_osqp_reads_its_qp_off_the_problem_functions() -> None:
    """P is the costs' Hessians (2 Q, 2 R); constraint rows are the functions' Jacobians."""
    pb = MPCProblem(
        model=Bicycle(), state_weights=(0.8, 0.5, 0.3), input_weights=(0.2, 0.1), np_min=6, np_max=6
    )
    be = OSQPBackend(pb)
    nc = pb.control_horizon(6)
    weights = np.concatenate([np.tile(pb.state_weights, 6), np.tile(pb.input_weights, nc)])
    np.testing.assert_array_equal(be._qps[6].hessian, 2.0 * weights)
    k = pb.steer_slope
    assert be._steering is not None and k is not None
    np.testing.assert_array_equal(be._steering.jacobians[0], [[-k, 1.0], [-k, -1.0]])
    np.testing.assert_array_equal(be._rate.jacobians[0], np.eye(2))
    np.testing.assert_array_equal(be._rate.jacobians[1], -np.eye(2))


def test_the_stage_charged_cost_is_the_same_problem_in_every_backend() -> None:
    """``input_stages: prediction`` and a terminal weight: SQP, IPOPT, fatrop and the OSQP
    LTV transcriptions all minimise the numeric :meth:`MPCProblem.cost`."""
    pb = MPCProblem(
        model=Unicycle(), np_min=12, np_max=12, input_stages="prediction", terminal_weight=2.0
    )
    sqp = CasadiBackend(pb)
    ipopt = CasadiBackend(pb, CasadiOptions(solver="ipopt", hessian="exact"))
    fatrop = CasadiBackend(pb, CasadiOptions(solver="fatrop"))
    qp = OSQPBackend(pb)
    rng = np.random.default_rng(12)
    for _ in range(8):
        state, x_ref, u_ref, prev = arc_reference(12, rng)
        state = np.array([0.0, 0.0, state[2]]) + rng.normal(0, [0.02, 0.02, 0.05])
        a, b, c, d = (be.solve(state, x_ref, u_ref, prev) for be in (sqp, ipopt, fatrop, qp))
        assert a.ok and b.ok and c.ok and d.ok
        assert a.cost <= b.cost * (1 + 1e-3) + 1e-9
        assert c.cost == pytest.approx(a.cost, rel=1e-3, abs=1e-8)
        assert a.cost <= d.cost * (1 + 1e-6) + 1e-9 and d.cost <= a.cost * 1.05 + 1e-9
