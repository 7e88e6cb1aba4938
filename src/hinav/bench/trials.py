"""One trial of a sweep: the work item handed to a worker and the record it returns.

:func:`run_trial` builds the trial's world from the suite's seeded generator, runs the
episode (or the suite's analytic stand-in, :attr:`~hinav.bench.suite.Suite.analytic`)
and returns its :class:`~hinav.bench.store.TrialRecord`; it never raises (an exception
becomes an ``error`` row). See :mod:`hinav.bench.runner` for the sweep around it.
"""

from __future__ import annotations

import math
import os
import socket
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from hinav import __version__ as HINAV_VERSION
from hinav.bench.store import TrialRecord, encode_log, utc_now
from hinav.bench.suite import Method, Suite, trial_seed
from hinav.errors import InputError
from hinav.sim.metrics import wall_clock

HORIZON_COLUMNS = ("np", "nc")
"""Log columns summarised into deterministic metrics ``<col>_mean``, ``_min``, ``_max``."""


# ============================================================================ work items


@dataclass(frozen=True)
class TrialTask:
    """One trial to run (pickled to a worker).

    Attributes:
        suite: The suite (its generator builds the world in the worker).
        method: The method.
        trial: Trial index.
        seed: Base seed of the sweep.
        config_hash: ``suite.config_hash(method)``.
        keep_log: Whether to return the compressed per-cycle log.
        estimated_s: Scheduling weight (longest trials first).
    """

    suite: Suite
    method: Method
    trial: int
    seed: int
    config_hash: str
    keep_log: bool
    estimated_s: float = 1.0

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.suite.name, self.method.name, self.trial)


def one_line(exc: BaseException) -> str:
    """An exception as one line: ``InputError`` messages as they are, others with their type."""
    msg = str(exc) if isinstance(exc, InputError) else f"{type(exc).__name__}: {exc}"
    return " ".join(msg.split()) or type(exc).__name__


def _clean(obj: Any) -> Any:
    """JSON-ready copy: numpy scalars to Python, non-finite floats to ``None``."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _stats(values: np.ndarray) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return {}
    return {
        "mean": float(np.mean(v)),
        "p95": float(np.percentile(v, 95)),
        "p99": float(np.percentile(v, 99)),
        "max": float(v.max()),
    }


def error_record(
    task: TrialTask, exc: BaseException | str, *, started: str | None = None, wall_s: float = 0.0
) -> TrialRecord:
    """The ``error`` row of a trial that raised (or could not be run)."""
    now = utc_now()
    return TrialRecord(
        suite=task.suite.name,
        method=task.method.name,
        trial=task.trial,
        seed=task.seed,
        trial_seed=trial_seed(task.seed, task.trial),
        config_hash=task.config_hash,
        config=task.method.config(),
        status="error",
        error=exc if isinstance(exc, str) else one_line(exc),
        metrics={},
        timings={"wall_s": wall_s},
        wall_s=wall_s,
        started_at=started or now,
        finished_at=now,
        worker=f"{socket.gethostname()}:{os.getpid()}",
        hinav_version=HINAV_VERSION,
    )


def run_trial(task: TrialTask) -> TrialRecord:
    """Run one trial in this process; never raises (an exception becomes an ``error`` row)."""
    started = utc_now()
    t0 = time.perf_counter()
    if task.suite.analytic is not None:
        return _analytic_trial(task, started, t0)
    try:
        from hinav.sim.episode import run_episode

        spec = task.suite.spec(task.trial, task.seed, task.method)
        scenario = task.suite.scenario(task.trial, task.seed, task.method)
        result = run_episode(
            scenario,
            planner=task.method.planner,
            controller=task.method.controller,
            planner_params=dict(task.method.planner_params),
            controller_params=dict(task.method.controller_params),
            seed=trial_seed(task.seed, task.trial),
        )
        metrics = {k: v for k, v in result.metrics.items() if not wall_clock(k)}
        for col in HORIZON_COLUMNS:
            if col in result.log.columns:
                vals = result.log[col][np.isfinite(result.log[col])]
                if len(vals):
                    metrics.update(
                        {
                            f"{col}_mean": float(vals.mean()),
                            f"{col}_min": float(vals.min()),
                            f"{col}_max": float(vals.max()),
                        }
                    )
        if task.suite.extra_metrics is not None:
            metrics.update(task.suite.extra_metrics(scenario, result))
        wall = time.perf_counter() - t0
        timings: dict[str, Any] = {"wall_s": wall}
        for name, values in result.log.timing.items():
            timings.update({f"{name}_{k}": v for k, v in _stats(values).items()})
        timings.update({k: v for k, v in result.metrics.items() if wall_clock(k)})
        npz = None
        if task.keep_log:
            npz = encode_log(
                result.log.columns,
                result.log.timing,
                legends=result.log.legends,
                meta=result.log.meta,
                global_path=result.global_path.points,
                local_paths=result.local_paths,
                final_pose=result.final_pose,
            )
        return TrialRecord(
            suite=task.suite.name,
            method=task.method.name,
            trial=task.trial,
            seed=task.seed,
            trial_seed=trial_seed(task.seed, task.trial),
            config_hash=task.config_hash,
            config=task.method.config(),
            status=result.status,
            error=None,
            metrics=_clean(metrics),
            timings=_clean(timings),
            wall_s=wall,
            started_at=started,
            finished_at=utc_now(),
            worker=f"{socket.gethostname()}:{os.getpid()}",
            hinav_version=HINAV_VERSION,
            log_scenario=_clean(spec) if task.keep_log else None,
            log_npz=npz,
        )
    except Exception as exc:
        return error_record(task, exc, started=started, wall_s=time.perf_counter() - t0)


def _analytic_trial(task: TrialTask, started: str, t0: float) -> TrialRecord:
    """A trial of a suite whose episodes are analytic (:attr:`Suite.analytic`)."""
    assert task.suite.analytic is not None
    try:
        status, metrics = task.suite.analytic(task.method, task.trial, task.seed)
    except Exception as exc:
        return error_record(task, exc, started=started, wall_s=time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    return TrialRecord(
        suite=task.suite.name,
        method=task.method.name,
        trial=task.trial,
        seed=task.seed,
        trial_seed=trial_seed(task.seed, task.trial),
        config_hash=task.config_hash,
        config=task.method.config(),
        status=status,
        error=None,
        metrics=_clean(metrics),
        timings={"wall_s": wall},
        wall_s=wall,
        started_at=started,
        finished_at=utc_now(),
        worker=f"{socket.gethostname()}:{os.getpid()}",
        hinav_version=HINAV_VERSION,
    )


__all__ = ["HORIZON_COLUMNS", "TrialTask", "error_record", "one_line", "run_trial"]
