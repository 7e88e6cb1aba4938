"""Closed-loop timings (issue 16, "real-time by construction"): the ``loop`` group of
``hinav perf``.

* ``mpc_tracker_step_np20``: one cycle of the adaptive MPC tracker (its Python wrapper:
  projection, speed profile, adaptation, reference, checks and conversions, plus the
  solve) at a fixed ``Np = 20``, beside the solve alone (the backend's solver call with
  its parameter packing, timed inside the same cycles). ``step_over_solve`` is the ratio
  of the medians, wrapper + solve over solve (1 would be a free wrapper). The tracker
  follows :func:`~hinav.bench.perf_mpc.perf_path` at 0.3 m/s with its own commands
  applied to an exact kinematic plant, so every cycle is a real one (warm starts, the
  projection window, the look-ahead state).
* ``closed_loop_aisle``: one whole episode of the bundled ``aisle`` scenario, as
  ``hinav run aisle`` runs it. ``rtf_cpu`` is the real-time factor in CPU time,
  simulated seconds over the process's CPU seconds (``time.process_time``); ``median_ms``
  is the CPU time per control cycle. The shares split that CPU time between the
  simulator (``sim_share``), the planning layer (``planner_share``), the tracker
  (``tracker_share``), the safety layer (``safety_share``) and the rest of the episode
  loop (``other_share``: logging, projections for the log, metrics).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.bench.perf_common import PerfRecord
from hinav.bench.perf_mpc import perf_path
from hinav.control.mpc.tracker import AdaptiveMPCConfig, MPCTracker
from hinav.core.lidar import Scan
from hinav.core.models import Unicycle
from hinav.core.observation import Observation
from hinav.interfaces.types import Reference, ReferenceKind

TRACKER_HORIZON = 20
"""Prediction horizon of ``mpc_tracker_step_np20`` [steps]."""

_PERIOD = 0.1  # control period [s]
_NO_BEAMS = np.zeros(0)  # the tracker reads no scan


def _timed(fn: Callable[..., Any], sink: list[float], clock: Callable[[], float]) -> Any:
    """``fn`` wrapped so that each call's duration [ms] on ``clock`` is appended to ``sink``."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        try:
            return fn(*args, **kwargs)
        finally:
            sink.append(1e3 * (clock() - t0))

    return wrapper


def tracker_step_record(repeats: int = 200, seed: int = 0) -> PerfRecord:
    """``mpc_tracker_step_np20``: the tracker's cycle beside its solve (see the module).

    Args:
        repeats: Timed cycles (after 5 untimed ones).
        seed: Seed of the start offset from the path.

    Returns:
        ``{name, median_ms, p99_ms, reference_median_ms: None, ratio: None, repeats, np,
        backend, solve_median_ms, solve_p99_ms, wrapper_median_ms, step_over_solve}``.
    """
    if repeats < 1:
        raise ValueError("repeats must be >= 1")
    model = Unicycle()
    config = AdaptiveMPCConfig(np_min=TRACKER_HORIZON, np_max=TRACKER_HORIZON)
    tracker = MPCTracker(config, model, _PERIOD, seed=seed)
    solves: list[float] = []
    # the solver call alone (CasADi nlpsol, parameter packing, reading the result)
    _solve = getattr(tracker.backend, "_solve")  # noqa: B009
    setattr(tracker.backend, "_solve", _timed(_solve, solves, time.perf_counter))  # noqa: B010
    path = perf_path()
    ref = Reference(
        path=path,
        kind=ReferenceKind.GLOBAL,
        version=0,
        speed=0.3,
        goal=np.asarray(path.end, dtype=float),
    )
    rng = np.random.default_rng(seed)
    pose = np.array([*path.point_at(0.5), float(path.heading_at(0.5))])
    pose += rng.normal(0.0, [0.03, 0.03, 0.05])
    velocity = np.zeros(2)
    warmup = 5
    steps: list[float] = []
    for i in range(warmup + repeats):
        t = i * _PERIOD
        scan = Scan(
            time=t, pose=pose, sensor_pose=pose, angles=_NO_BEAMS, ranges=_NO_BEAMS, range_max=1.0
        )
        obs = Observation(time=t, pose=pose.copy(), velocity=velocity.copy(), scan=scan)
        n_solves = len(solves)
        t0 = time.perf_counter()
        out = tracker.track(obs, ref)
        dt_ms = 1e3 * (time.perf_counter() - t0)
        if i >= warmup and len(solves) == n_solves + 1:  # a timed cycle that solved
            steps.append(dt_ms)
        else:
            del solves[n_solves:]
        velocity = np.asarray(out.command, dtype=float)
        pose = model.step(pose, velocity, _PERIOD)
    step_t = np.asarray(steps)
    solve_t = np.asarray(solves)
    if len(step_t) == 0:
        raise RuntimeError("the tracker never solved")
    med, solve_med = float(np.median(step_t)), float(np.median(solve_t))
    return {
        "name": f"mpc_tracker_step_np{TRACKER_HORIZON}",
        "median_ms": med,
        "p99_ms": float(np.percentile(step_t, 99)),
        "reference_median_ms": None,
        "ratio": None,
        "repeats": len(step_t),
        "np": TRACKER_HORIZON,
        "backend": config.backend,
        "solve_median_ms": solve_med,
        "solve_p99_ms": float(np.percentile(solve_t, 99)),
        "wrapper_median_ms": float(np.median(step_t - solve_t)),
        "step_over_solve": med / solve_med if solve_med > 0 else None,
    }


class _Clocks:
    """CPU time [s] spent in the parts of one episode (``time.process_time``)."""

    def __init__(self) -> None:
        self.parts: dict[str, list[float]] = {
            "sim": [],
            "planner": [],
            "tracker": [],
            "safety": [],
        }

    def wrap(self, part: str, fn: Callable[..., Any]) -> Any:
        return _timed(fn, self.parts[part], time.process_time)

    def total_ms(self, part: str) -> float:
        return float(sum(self.parts[part]))


@contextmanager
def _instrumented(clocks: _Clocks) -> Iterator[None]:
    """Time the simulator, planner, tracker and safety layer of the episodes run inside.

    The episode loop's own builders are swapped for ones that wrap the methods of the
    objects they build (instance attributes; the classes are untouched) and restored on
    exit.
    """
    from hinav.sim import episode

    build_navigator = getattr(episode, "build_navigator")  # noqa: B009
    simulator = getattr(episode, "Simulator")  # noqa: B009

    def build(*args: Any, **kwargs: Any) -> Any:
        nav = build_navigator(*args, **kwargs)
        _wrap_method(nav.planner, "plan", clocks, "planner")
        _wrap_method(nav.tracker, "track", clocks, "tracker")
        if nav.safety is not None:
            _wrap_method(nav.safety, "guard", clocks, "safety")
        return nav

    def make_sim(*args: Any, **kwargs: Any) -> Any:
        sim = simulator(*args, **kwargs)
        _wrap_method(sim, "step", clocks, "sim")
        return sim

    setattr(episode, "build_navigator", build)  # noqa: B010
    setattr(episode, "Simulator", make_sim)  # noqa: B010
    try:
        yield
    finally:
        setattr(episode, "build_navigator", build_navigator)  # noqa: B010
        setattr(episode, "Simulator", simulator)  # noqa: B010


def _wrap_method(obj: object, method: str, clocks: _Clocks, part: str) -> None:
    """Time ``obj.method`` into ``clocks`` (an instance attribute over the bound method)."""
    setattr(obj, method, clocks.wrap(part, getattr(obj, method)))


def closed_loop_record(scenario: str = "aisle", max_time: float | None = None) -> PerfRecord:
    """``closed_loop_<scenario>``: one whole episode's CPU time and its shares.

    Args:
        scenario: A bundled scenario's name (or a scenario file).
        max_time: Cut the episode at this time [s] (tests); ``None``: the scenario's own.

    Returns:
        ``{name, median_ms (CPU per cycle), p99_ms (wall clock, the episode's
        control_ms), reference_median_ms: None, ratio: None, repeats (cycles), sim_time_s,
        cpu_s, rtf_cpu, status, sim_share, planner_share, tracker_share, safety_share,
        other_share}``.
    """
    from hinav.scenario.spec import load_scenario
    from hinav.sim.episode import run_episode

    scn = load_scenario(scenario)
    if max_time is not None:
        sim = scn.spec.sim.model_copy(update={"max_time": float(max_time)})
        scn = replace(scn, spec=scn.spec.model_copy(update={"sim": sim}))
    clocks = _Clocks()
    with _instrumented(clocks):
        t0 = time.process_time()
        result = run_episode(scn)
        cpu_s = time.process_time() - t0
    sim_time = float(result.metrics["time_s"])
    control: FloatArray = np.asarray(result.log.timing.get("control_ms", [np.nan]), dtype=float)
    cycles = len(control)
    cpu_ms = 1e3 * cpu_s
    shares = {f"{p}_share": clocks.total_ms(p) / cpu_ms for p in clocks.parts}
    shares["other_share"] = 1.0 - sum(shares.values())
    return {
        "name": f"closed_loop_{scn.name}",
        "median_ms": cpu_ms / max(cycles, 1),
        "p99_ms": float(np.percentile(control, 99)),
        "reference_median_ms": None,
        "ratio": None,
        "repeats": cycles,
        "sim_time_s": sim_time,
        "cpu_s": cpu_s,
        "rtf_cpu": sim_time / cpu_s if cpu_s > 0 else None,
        "status": str(result.status),
        **shares,
    }


def loop_records(repeats: int = 200) -> list[PerfRecord]:
    """The ``loop`` group: ``mpc_tracker_step_np20`` and ``closed_loop_aisle``."""
    return [tracker_step_record(repeats), closed_loop_record("aisle")]
