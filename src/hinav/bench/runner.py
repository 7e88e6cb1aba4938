"""Run a suite's methods x trials in parallel and write every finished trial at once.

The parent process plans the work (every ``(suite, method, trial)`` not already in the
store), hands the trials to worker processes — joblib's ``loky`` backend by default, a
dask cluster with ``scheduler="tcp://host:port"`` — and writes each trial to the store
the moment it comes back (``Parallel(return_as="generator_unordered")`` /
``distributed.as_completed``), one committed transaction per trial. Only the parent
writes, so there is never a concurrent writer.

Seeding: the world of trial ``k`` is ``suite.scenario(k, seed)`` and its episode seed is
``trial_seed(seed, k)`` (``SeedSequence(entropy=seed, spawn_key=(k,))``): every method of
a trial sees the same world and the same random streams, and a trial's result depends only
on ``(suite, method, k, seed)``, not on which worker ran it or in which order. So the same
seed gives identical rows apart from timings and timestamps.

Resume: a trial is skipped when the store holds it with the same config hash
(:meth:`Suite.config_hash`: method config + generator version and parameters + hinav
version) and a status other than ``error``; ``error`` rows (a harness failure, not a
result: a missing component, a crashed worker) are run again and replaced. A store whose
rows have another hash (another world selection, changed worlds or stacks), or that holds
suites or methods the resumed sweep does not have, is refused: a store never mixes two
sweeps. Because a row is committed only when its trial is complete, a sweep
killed at any moment (SIGKILL included) and resumed loses and repeats nothing; at most the
trials that were running are run again from scratch. Without ``resume`` a directory that
already holds results is refused. Resuming with another base seed than the stored one is
refused (it would mix two sweeps).

A trial that raises is recorded with status ``error`` and the one-line message; it never
stops the sweep.
"""

from __future__ import annotations

import os
import threading
import time
import uuid
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from hinav.bench.store import STORE_NAME, Store, TrialRecord
from hinav.bench.suites import Method, Suite, resolve_suites
from hinav.bench.trials import HORIZON_COLUMNS, TrialTask, error_record, one_line, run_trial
from hinav.errors import InputError
from hinav.io.outputs import writable_dir

# ============================================================================ executors


_WATCHED_PARENT: int | None = None


def _watch_parent() -> None:
    """In a worker process: end it when the process that started the sweep is gone.

    A sweep killed with SIGKILL cannot stop its workers itself; each worker polls its
    parent and exits as soon as it is re-parented (the sweep's store keeps every finished
    trial, so ``--resume`` finishes the sweep).
    """
    global _WATCHED_PARENT
    parent = os.getppid()
    if parent == _WATCHED_PARENT:
        return
    _WATCHED_PARENT = parent

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(EXIT_ORPHANED)

    threading.Thread(target=watch, name="hinav-parent-watch", daemon=True).start()


PARENT_POLL_S = 0.25
"""[s] How often a worker checks that the sweep's process is alive."""
EXIT_ORPHANED = 70
"""Exit status of a worker whose sweep process died."""


def _worker_trial(task: TrialTask) -> TrialRecord:
    _watch_parent()
    return run_trial(task)


def _joblib_map(tasks: Sequence[TrialTask], jobs: int) -> Iterator[TrialRecord]:
    from joblib import Parallel, delayed

    parallel = Parallel(
        n_jobs=jobs,
        backend="loky",
        return_as="generator_unordered",
        batch_size=1,
        pre_dispatch="2*n_jobs",
    )
    yield from parallel(delayed(_worker_trial)(t) for t in tasks)


def _dask_map(tasks: Sequence[TrialTask], address: str) -> Iterator[TrialRecord]:
    import importlib

    try:
        distributed: Any = importlib.import_module("distributed")  # optional extra, untyped
    except ImportError:
        raise InputError(
            "--scheduler needs dask's distributed scheduler: pip install 'hinav[dask]'",
            field="--scheduler",
        ) from None
    try:
        client = distributed.Client(address, timeout=20)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(
            f"cannot connect to the dask scheduler {address!r}: {one_line(exc)}",
            field="--scheduler",
        ) from None
    tag = uuid.uuid4().hex[:8]
    try:
        by_key: dict[str, TrialTask] = {}
        futures = []
        for t in tasks:
            key = f"hinav-trial-{t.suite.name}-{t.method.name}-{t.trial}-{tag}"
            by_key[key] = t
            futures.append(client.submit(run_trial, t, key=key, pure=False))
        for fut in distributed.as_completed(futures):
            try:
                rec = fut.result()
            except Exception as exc:  # a worker died: the trial did not run
                rec = error_record(by_key[str(fut.key)], exc)
            fut.release()
            yield rec
    finally:
        client.close()


def run_tasks(
    tasks: Sequence[TrialTask], *, jobs: int = 1, scheduler: str | None = None
) -> Iterator[TrialRecord]:
    """Run ``tasks`` on the sweep's workers and yield each record as it finishes (in any
    order): in this process for ``jobs == 1``, else on ``jobs`` loky worker processes, or
    on the dask cluster at ``scheduler``. A trial that raises comes back as an ``error``
    record; a worker pool that breaks down raises.

    Raises:
        InputError: An unreachable ``scheduler`` (or dask not installed).
    """
    if not tasks:
        return iter(())
    if scheduler is not None:
        return _dask_map(tasks, scheduler)
    if jobs == 1:
        return (run_trial(t) for t in tasks)
    return _joblib_map(tasks, jobs)


# ============================================================================ the sweep


@dataclass
class SweepResult:
    """What a sweep did.

    Attributes:
        out_dir: The sweep directory.
        suites: Names of the suites swept.
        planned: Trials in the sweep (methods x trials over the suites).
        skipped: Trials already in the store (resume).
        ran: Trials run and written now.
        errors: Of those, trials recorded as ``error``.
        failed: Of those, episodes that ran but did not succeed.
        not_run: Trials neither in the store nor run (the worker pool broke down).
        wall_s: Wall time of the sweep [s].
        warnings: Human-readable notes (missing components, a broken pool).
    """

    out_dir: FsPath
    suites: list[str]
    planned: int = 0
    skipped: int = 0
    ran: int = 0
    errors: int = 0
    failed: int = 0
    not_run: int = 0
    wall_s: float = 0.0
    warnings: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """Whether every trial of the sweep ran (episodes may have failed)."""
        return self.errors == 0 and self.not_run == 0

    @property
    def store_path(self) -> FsPath:
        return self.out_dir / STORE_NAME


def missing_component(method: Method) -> str | None:
    """Why ``method`` cannot run here (an unregistered planner or controller), or ``None``."""
    from hinav.interfaces.registry import CONTROLLERS, PLANNERS
    from hinav.scenario.stack import load_components

    load_components()
    for reg, name in ((PLANNERS, method.planner), (CONTROLLERS, method.controller)):
        if name not in reg:
            known = ", ".join(reg.names()) or "none"
            return f"unknown {reg.kind} {name!r} (known: {known})"
    return None


def _check_int(name: str, value: int, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise InputError(f"must be an integer >= {minimum}, got {value!r}", field=name)
    return int(value)


def run_suite(
    suite: Suite | str | Sequence[Suite],
    *,
    trials: int | None = None,
    jobs: int = 1,
    seed: int = 0,
    out_dir: str | FsPath,
    resume: bool = False,
    scheduler: str | None = None,
    progress: bool = True,
    keep_logs: int = 2,
) -> SweepResult:
    """Run every method x trial of one or more suites into ``out_dir/results.sqlite``.

    Args:
        suite: A suite, a suite name (``all`` for the paper suites) or a list of suites.
        trials: Trials per suite (default: each suite's ``default_trials``).
        jobs: Worker processes for joblib (ignored with ``scheduler``).
        seed: Base seed (>= 0); see the module docstring.
        out_dir: The sweep directory.
        resume: Finish the sweep stored in ``out_dir`` instead of refusing it.
        scheduler: Address of a dask scheduler (``tcp://host:port``), or ``None`` for joblib.
            The cluster's workers must have hinav installed; each row records the
            ``host:pid`` and hinav version of the worker that ran it.
        progress: Show a rich progress bar on stderr.
        keep_logs: Keep the per-cycle log of trials ``0 .. keep_logs - 1`` of each method.

    Returns:
        A :class:`SweepResult`.

    Raises:
        InputError: Invalid arguments, an unknown suite, a directory that already holds
            results without ``resume``, a resume with another seed, an unreachable
            scheduler.
    """
    suites = (
        resolve_suites(suite)
        if isinstance(suite, str)
        else ([suite] if isinstance(suite, Suite) else list(suite))
    )
    if trials is not None:
        trials = _check_int("--trials", trials, 1)
    jobs = _check_int("--jobs", jobs, 1)
    seed = _check_int("--seed", seed, 0)
    keep_logs = _check_int("--keep-logs", keep_logs, 0)
    out = FsPath(out_dir)
    writable_dir(out, "--out")
    store_file = out / STORE_NAME
    result = SweepResult(out_dir=out, suites=[s.name for s in suites])
    t_start = time.perf_counter()
    if store_file.exists() and not resume:
        with Store(store_file) as existing:
            n = existing.count()
        if n:
            raise InputError(
                f"already holds results ({n} trials); pass --resume to finish that sweep "
                "or choose another --out",
                source=out,
            )
    with Store(store_file) as store:
        if resume:
            _same_sweep(store, suites, out)
        todo: list[TrialTask] = []
        early: list[TrialRecord] = []
        for s in suites:
            stored_seeds = store.seeds(s.name) - {seed}
            if stored_seeds:
                raise InputError(
                    f"holds suite {s.name!r} run with seed {sorted(stored_seeds)[0]}; resume "
                    "with that --seed or choose another --out",
                    source=out,
                )
            done = store.done(s.name)
            n_trials = trials if trials is not None else s.default_trials
            for m in s.methods:
                chash = s.config_hash(m)
                why = missing_component(m)
                if why is not None:
                    result.warnings.append(
                        f"{s.name}: method {m.name}: {why}; its trials are recorded as errors"
                    )
                for k in range(n_trials):
                    result.planned += 1
                    prev = done.get((m.name, k))
                    if prev is not None and prev[0] == chash and prev[1] != "error":
                        result.skipped += 1
                        continue
                    task = TrialTask(
                        suite=s,
                        method=m,
                        trial=k,
                        seed=seed,
                        config_hash=chash,
                        keep_log=k < keep_logs,
                        estimated_s=s.estimated_s,
                    )
                    if why is not None:
                        early.append(error_record(task, why))
                    else:
                        todo.append(task)
        # Longest first (better packing on few workers), trial-major within a suite.
        todo.sort(key=lambda t: (-t.estimated_s, t.suite.name, t.trial, t.method.name))
        _sweep(store, early, todo, result, jobs=jobs, scheduler=scheduler, progress=progress)
    result.wall_s = time.perf_counter() - t_start
    return result


def _same_sweep(store: Store, suites: Sequence[Suite], out: FsPath) -> None:
    """A resumed sweep is the stored one: the same suites, methods and parameters (the
    seed is checked per suite by the caller); never a mixed store."""
    stored = set(store.suites())
    if not stored:
        return
    wanted = {s.name for s in suites}
    if stored - wanted:  # a suite of the sweep may have no finished trial yet
        raise InputError(
            f"holds the sweep of {', '.join(sorted(stored))}, not of {', '.join(sorted(wanted))}"
            "; resume with the same suite or choose another --out",
            source=out,
        )
    for s in suites:
        methods = store.methods(s.name)
        for m in s.methods:
            hashes = methods.pop(m.name, set())
            if hashes and hashes != {s.config_hash(m)}:
                raise InputError(
                    f"suite {s.name!r}, method {m.name!r} was stored with other parameters "
                    "(another world selection, or its worlds or stack changed since): resume "
                    "it with the selection that started it, or choose another --out",
                    source=out,
                )
        if methods:
            raise InputError(
                f"suite {s.name!r} holds methods this suite no longer has "
                f"({', '.join(sorted(methods))}); choose another --out",
                source=out,
            )


def _sweep(
    store: Store,
    early: list[TrialRecord],
    todo: list[TrialTask],
    result: SweepResult,
    *,
    jobs: int,
    scheduler: str | None,
    progress: bool,
) -> None:
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    total = len(early) + len(todo)
    console = Console(stderr=True)
    for w in result.warnings:
        console.print(f"warning: {w}", markup=False, highlight=False)
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("[red]{task.fields[failed]} failed[/] [magenta]{task.fields[errors]} errors"),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
        console=console,
        disable=not progress,
        transient=False,
    )
    label = ", ".join(result.suites)
    with bar:
        tid = bar.add_task(f"bench {label}", total=total, failed=0, errors=0)

        def record(rec: TrialRecord) -> None:
            store.write(rec)
            result.ran += 1
            if rec.status == "error":
                result.errors += 1
            elif rec.status != "succeeded":
                result.failed += 1
            bar.update(tid, advance=1, failed=result.failed, errors=result.errors)

        for rec in early:
            record(rec)
        if not todo:
            return
        records: Iterable[TrialRecord] = run_tasks(todo, jobs=jobs, scheduler=scheduler)
        written = 0
        try:
            for rec in records:
                record(rec)
                written += 1
        except InputError:
            raise
        except Exception as exc:  # the pool itself broke (a worker killed by the OS, ...)
            result.not_run = len(todo) - written
            result.warnings.append(
                f"the worker pool failed ({one_line(exc)}); {result.not_run} trials did not "
                "run: run again with --resume to finish"
            )
            console.print(f"error: {result.warnings[-1]}", markup=False, highlight=False)


__all__ = [
    "HORIZON_COLUMNS",
    "SweepResult",
    "TrialTask",
    "error_record",
    "missing_component",
    "one_line",
    "run_suite",
    "run_tasks",
    "run_trial",
]
