"""The MPC tracker's compiled loops give numpy's floats bit for bit, on random inputs.

Each kernel of :mod:`hinav.control.mpc.kernels` (and each plain-float check of
:class:`MPCProblem`) is compared with the numpy form it replaces (run with the kernels
switched off), on random paths, grids, stations and input sequences.
"""

from __future__ import annotations

import numpy as np
import pytest

from hinav.control.mpc.adaptive import AdaptationConfig, adapt
from hinav.control.mpc.compiled import kernels, use_compiled, warm_up
from hinav.control.mpc.problem import MPCProblem, unwrap_headings
from hinav.control.mpc.reference import (
    desired_speed,
    reference_kernel,
    reference_trajectory,
    speed_profile,
    speed_stations,
)
from hinav.control.mpc.tracker import rejoin
from hinav.core.models import Bicycle, Unicycle
from hinav.core.path import Path

pytestmark = pytest.mark.skipif(kernels() is None, reason="numba missing")

MODELS = (Unicycle(), Bicycle())


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit (the sign of zero included)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def random_path(rng: np.random.Generator) -> Path:
    """A wiggly random polyline (2 .. 60 vertices, uneven spacing, sharp and soft turns)."""
    n = int(rng.integers(2, 60))
    steps = rng.uniform(0.005, 0.3, n - 1)
    turns = rng.normal(0.0, rng.choice([0.05, 0.5, 1.5]), n - 1)
    heading = rng.uniform(-np.pi, np.pi) + np.cumsum(turns)
    pts = np.vstack(
        [
            [0.0, 0.0],
            np.cumsum(np.column_stack([steps * np.cos(heading), steps * np.sin(heading)]), 0),
        ]
    )
    return Path(pts + rng.normal(0.0, 3.0, 2), curvature_window=float(rng.choice([0.1, 0.2])))


@pytest.fixture(scope="module")
def rng() -> np.random.Generator:
    warm_up()
    return np.random.default_rng(20240607)


def test_curvature_is_numpys(rng: np.random.Generator) -> None:
    k = kernels()
    assert k is not None
    for _ in range(300):
        path = random_path(rng)
        s = rng.uniform(-0.5, path.length + 0.5, int(rng.integers(1, 80)))
        s[: min(3, len(s))] = [0.0, path.length, path.s[len(path.s) // 2]][: min(3, len(s))]
        segments, _, h = path.kernel_args()
        assert same(k.curvature(*segments, h, s), path.curvature_at(s))


def test_speed_profile_and_stations_are_numpys(rng: np.random.Generator) -> None:
    for _ in range(300):
        path, model = random_path(rng), MODELS[int(rng.integers(2))]
        s0 = float(rng.uniform(0.0, path.length))
        args = dict(
            max_lateral_accel=float(rng.uniform(0.1, 2.0)),
            stop_at_end=bool(rng.integers(2)),
            min_speed=float(rng.choice([0.0, 0.05, 0.2])),
        )
        cruise, span = float(rng.uniform(-0.1, 1.0)), float(rng.uniform(0.0, 2.0))
        np_, period = int(rng.integers(1, 30)), float(rng.choice([0.05, 0.1]))
        s_grid, v_grid = speed_profile(path, s0, span, cruise, model, **args)
        stations = speed_stations(s0, np_, period, s_grid, v_grid)
        with use_compiled(False):
            s_ref, v_ref = speed_profile(path, s0, span, cruise, model, **args)
            assert same(desired_speed(path, s_grid, cruise, model, **args), v_grid)
            stations_ref = speed_stations(s0, np_, period, s_ref, v_ref)
        assert same(s_grid, s_ref) and same(v_grid, v_ref)
        assert same(stations, stations_ref)


def test_reference_and_rejoin_are_numpys(rng: np.random.Generator) -> None:
    for _ in range(300):
        path, model = random_path(rng), MODELS[int(rng.integers(2))]
        s0 = float(rng.uniform(0.0, path.length))
        s_grid, v_grid = speed_profile(
            path, s0, 1.5, 0.3, model, max_lateral_accel=0.5, stop_at_end=True, min_speed=0.05
        )
        stations = speed_stations(s0, int(rng.integers(1, 25)), 0.1, s_grid, v_grid)
        if rng.random() < 0.3:  # even stations, also beyond the ends of the path
            stations = np.linspace(s0 - 0.2, s0 + float(rng.uniform(0.0, 3.0)), len(stations))
        lateral = float(rng.choice([0.0, rng.normal(0.0, 0.3)]))
        distance = float(rng.choice([0.0, 0.5, 1.0]))
        fast = reference_kernel(path, stations, s_grid, v_grid, model, s0, lateral, distance)
        plain = reference_trajectory(path, stations, s_grid, v_grid, model)
        with use_compiled(False):
            ref = reference_trajectory(path, stations, s_grid, v_grid, model)
        moved = rejoin(ref, s0, lateral, distance)
        assert fast is not None
        assert same(plain.states, ref.states) and same(plain.inputs, ref.inputs)
        assert same(fast.states, moved.states) and same(fast.inputs, moved.inputs)
        assert same(fast.stations, moved.stations)


def test_adaptation_is_numpys(rng: np.random.Generator) -> None:
    cfg = AdaptationConfig()
    for _ in range(300):
        path = random_path(rng)
        s_near = float(rng.uniform(0.0, path.length))
        args = (path, s_near, float(rng.uniform(0.0, 0.3)), float(rng.uniform(0.15, 0.6)))
        rest = (float(rng.uniform(0.0, 0.4)), float(rng.uniform(0.0, 0.4)), 0.1, cfg, 5, 20, 0.4)
        fast = adapt(*args, *rest)
        with use_compiled(False):
            ref = adapt(*args, *rest)
        assert fast == ref or (np.isnan(fast.c_ref) and np.isnan(ref.c_ref))


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
def test_prediction_unwrap_and_violation_are_numpys(
    rng: np.random.Generator, model: Unicycle
) -> None:
    problem = MPCProblem(model=model)
    for _ in range(500):
        nc = int(rng.integers(1, 9))
        u = rng.normal([0.2, 0.0], [0.2, rng.choice([1e-5, 0.5])], (nc, 2))
        state = rng.normal(0.0, 4.0, 3)
        np_ = int(rng.integers(nc, 21))
        prev = rng.normal([0.2, 0.0], 0.3, 2)
        headings = rng.uniform(-4.0, 4.0, np_)
        fast = (problem.predict(state, u, np_), unwrap_headings(float(state[2]), headings))
        viol = problem.violation(u, prev)
        with use_compiled(False):
            ref = (problem.predict(state, u, np_), unwrap_headings(float(state[2]), headings))
        assert same(fast[0], ref[0]) and same(fast[1], ref[1])
        # the numpy form of the violation (the plain-float one runs up to 64 rows)
        p = problem.feasible_input(prev)
        du = np.diff(np.vstack([p, u]), axis=0)
        parts = [problem.u_lower - u, u - problem.u_upper]
        parts += [problem.du_lower - du, du - problem.du_upper]
        if problem.steer_slope is not None:
            parts.append(np.abs(u[:, 1]) - problem.steer_slope * u[:, 0])
        assert viol == max(0.0, max(float(np.max(part)) for part in parts))
