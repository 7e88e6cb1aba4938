"""``hinav tune``: a typer-compatible command function (registered by :mod:`hinav.cli`).

Exit codes: 0 when the study has its trials (trials that failed are results, counted in
the report) and its report is written; 1 when the worker pool broke down or no trial
completed (``--resume`` goes on); 2 for invalid input (a bad ``--params`` name or range,
an unknown suite, method or objective, a stored study with other options, the ``tune``
extra not installed); 143 when stopped by SIGTERM (``--resume`` goes on).
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from hinav.config import MAX_SEED
from hinav.errors import EXIT_FAILED, EXIT_INVALID, EXIT_OK, InputError

if TYPE_CHECKING:
    import optuna

    from hinav.bench.suite import Method, Suite
    from hinav.tune.report import HeldBack
    from hinav.tune.study import StudySpec

console = Console()
err_console = Console(stderr=True)

MAX_TRIALS = 100_000
MAX_BATCH = 256
MAX_JOBS = 256
FULL_STACK = "improved-dwa+adaptive-mpc"


def _fail(exc: InputError) -> typer.Exit:
    print(f"hinav: error: {exc}", file=sys.stderr, flush=True)
    return typer.Exit(EXIT_INVALID)


def _require_extra(sampler: str) -> None:
    for module in ("optuna", *(("cmaes",) if sampler == "cmaes" else ())):
        if importlib.util.find_spec(module) is None:
            raise _fail(
                InputError("needs the 'tune' extra: pip install 'hinav[tune]'", field="tune")
            )


def _method(suite: Suite, name: str | None) -> Method:
    if name is None:  # the full stack (the first such method: barn's Jackal), else the first
        full = [m for m in suite.methods if f"{m.planner}+{m.controller}" == FULL_STACK]
        return (full or list(suite.methods))[0]
    try:
        return suite.method(name)
    except KeyError:
        known = ", ".join(m.name for m in suite.methods)
        raise InputError(
            f"no method {name!r} in {suite.name} (known: {known})", field="--method"
        ) from None


def tune(
    suite: Annotated[str, typer.Argument(help="Suite to tune on (`hinav list`), e.g. barn.")],
    params: Annotated[
        str,
        typer.Option(
            help="Parameters to search, comma-separated dotted names or globs of the "
            "method's planner:/controller: fields, each optionally NAME=LOW:HIGH[:log], e.g. "
            "'planner.dwa.weights.*,controller.q'.",
        ),
    ],
    trials: Annotated[int, typer.Option(min=1, help="Trials of the study (in total).")] = 50,
    objective: Annotated[
        str,
        typer.Option(
            help="What to optimise: time, barn-score, success, iae, clearance, or several "
            "comma-separated (a Pareto front), e.g. success,time."
        ),
    ] = "time",
    sampler: Annotated[str, typer.Option(help="Optuna sampler: tpe or cmaes.")] = "tpe",
    method: Annotated[
        str | None,
        typer.Option(
            help=f"The suite's method to tune (default: its first {FULL_STACK}, else its first)."
        ),
    ] = None,
    worlds: Annotated[
        str | None,
        typer.Option(help="Worlds of a suite that takes a selection (as hinav bench --worlds)."),
    ] = None,
    tune_worlds: Annotated[
        int | None,
        typer.Option(min=1, help="Worlds each trial runs (default: the whole tuning part)."),
    ] = None,
    held_back_worlds: Annotated[
        int | None,
        typer.Option(min=1, help="Held-back worlds of the final check (default: all of them)."),
    ] = None,
    batch: Annotated[
        int,
        typer.Option(min=1, help="Trials asked and run together; part of the study's definition."),
    ] = 4,
    jobs: Annotated[
        int | None, typer.Option(min=1, help="Worker processes (default: the number of CPUs).")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="Run on a dask cluster at this address (tcp://host:port)."),
    ] = None,
    seed: Annotated[
        int,
        typer.Option(min=0, max=MAX_SEED, help="Seed of the sampler and of the worlds."),
    ] = 0,
    out: Annotated[
        FsPath | None, typer.Option(help="Study directory (default: out/tune/<suite>).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Go on with the study stored in --out.")
    ] = False,
    check: Annotated[
        bool,
        typer.Option(
            "--held-back/--no-held-back", help="Run the best and the defaults on held-back worlds."
        ),
    ] = True,
    figures: Annotated[bool, typer.Option(help="Draw the report's figures.")] = True,
    progress: Annotated[bool, typer.Option(help="Show the progress bar.")] = True,
) -> None:
    """Tune a method's parameters on a suite's tuning worlds with Optuna; check the best on
    held-back worlds beside the defaults.

    Writes DIR/study.sqlite (the Optuna study), DIR/results.sqlite (every episode),
    DIR/best.yaml (an overlay for hinav run/bench --params), DIR/result.json and
    DIR/report.md with its figures. Needs pip install 'hinav\\[tune]'.

    Exit 0 when the study has its trials; 1 when the worker pool broke down or no trial
    completed; 2 for invalid input; 143 when stopped by SIGTERM (--resume goes on).
    """
    if sampler not in ("tpe", "cmaes"):
        raise _fail(InputError(f"must be tpe or cmaes, not {sampler!r}", field="--sampler"))
    _require_extra(sampler)
    from hinav.bench.suite import require_datasets, require_safety
    from hinav.bench.suites import resolve_suites
    from hinav.io.outputs import writable_dir
    from hinav.tune.objectives import parse_objectives
    from hinav.tune.space import resolve
    from hinav.tune.split import split_suite
    from hinav.tune.study import StudySpec

    try:
        for name, value, most in (
            ("--trials", trials, MAX_TRIALS),
            ("--batch", batch, MAX_BATCH),
            ("--jobs", jobs, MAX_JOBS),
        ):
            if value is not None and value > most:
                raise InputError(f"must be at most {most}, got {value}", field=name)
        if len(resolve_suites(suite)) != 1:
            raise InputError("tune on one suite, not a group", field="SUITE")
        require_datasets(resolve_suites(suite))
        full = suite if worlds is None else f"{suite}[{worlds}]"
        (the_suite,) = resolve_suites(full)
        the_method = _method(the_suite, method)
        the_suite = _only(the_suite, the_method)
        require_safety([the_suite], seed)
        objectives = parse_objectives(objective)
        for o in objectives:
            if o.needs is not None and o.needs not in the_suite.metrics:
                raise InputError(
                    f"{o.name!r} needs a suite that records {o.needs} (barn)", field="--objective"
                )
        if sampler == "cmaes" and len(objectives) > 1:
            raise InputError("cmaes optimises one objective; use tpe", field="--sampler")
        spec = StudySpec(
            suite=full,
            method=the_method,
            params=tuple(resolve(params, the_method)),
            objectives=tuple(objectives),
            sampler=sampler,
            seed=seed,
            batch=batch,
            split=split_suite(
                the_suite, seed, tune_worlds=tune_worlds, held_back_worlds=held_back_worlds
            ),
        )
        out_dir = out if out is not None else FsPath("out") / "tune" / suite
        writable_dir(out_dir, "--out")
        out_dir.mkdir(parents=True, exist_ok=True)
    except InputError as exc:
        raise _fail(exc) from None
    _run(
        spec,
        trials=trials,
        out_dir=out_dir,
        jobs=jobs if jobs is not None else max(os.cpu_count() or 1, 1),
        scheduler=scheduler,
        resume=resume,
        check=check,
        figures=figures,
        progress=progress,
    )


def _only(suite: Suite, method: Method) -> Suite:
    from dataclasses import replace

    return replace(suite, methods=(method,))


def _run(
    spec: StudySpec,
    *,
    trials: int,
    out_dir: FsPath,
    jobs: int,
    scheduler: str | None,
    resume: bool,
    check: bool,
    figures: bool,
    progress: bool,
) -> None:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from hinav.bench.store import STORE_NAME, Store
    from hinav.tune.report import held_back, write_report
    from hinav.tune.study import Evaluator, PoolFailed, recommended, run_study

    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[episodes]} episodes, best {task.fields[best]}"),
        TimeElapsedColumn(),
        console=err_console,
        disable=not progress,
    )
    task = bar.add_task(f"tune {spec.suite}", total=trials, episodes=0, best="-")
    held = None
    first = spec.objectives[0]
    state: dict[str, Any] = {"episodes": 0, "best": None}

    def on_episode(rec: Any) -> None:
        state["episodes"] += 1
        bar.update(task, episodes=state["episodes"])

    def on_trial(t: optuna.trial.FrozenTrial) -> None:
        if t.values is not None and (
            state["best"] is None or first.better(t.values[0], state["best"])
        ):
            state["best"] = t.values[0]
        best = "-" if state["best"] is None else f"{state['best']:.4g} ({first.name})"
        bar.update(task, completed=t.number + 1, best=best)

    try:
        with bar:
            result = run_study(
                spec,
                trials=trials,
                out_dir=out_dir,
                jobs=jobs,
                scheduler=scheduler,
                resume=resume,
                on_trial=on_trial,
                on_episode=on_episode,
            )
            best = recommended(spec, result.study)
            if check and best is not None:
                with Store(out_dir / STORE_NAME) as store:
                    held = held_back(spec, best, Evaluator(store, jobs, scheduler, on_episode))
        written = write_report(
            spec, result.study, out_dir, held=held, trials_wanted=trials, figures=figures
        )
    except InputError as exc:
        raise _fail(exc) from None
    except PoolFailed as exc:
        print(f"hinav: error: {exc}", file=sys.stderr, flush=True)
        raise typer.Exit(EXIT_FAILED) from None
    _print(spec, result.study, held)
    console.print(
        f"{result.asked} trials asked and {result.told} told now, {result.episodes} episodes run"
    )
    console.print("wrote " + ", ".join(str(p) for p in [out_dir / "study.sqlite", *written]))
    raise typer.Exit(EXIT_OK if best is not None else EXIT_FAILED)


def _print(spec: StudySpec, study: optuna.Study, held: HeldBack | None) -> None:
    from hinav.bench.tables import fmt_rate, fmt_stat
    from hinav.tune.study import recommended

    best = recommended(spec, study)
    states: dict[str, int] = {}
    for t in study.trials:
        states[t.state.name] = states.get(t.state.name, 0) + 1
    console.print(
        f"{len(study.trials)} trials ({', '.join(f'{k} {v}' for k, v in sorted(states.items()))})"
    )
    if best is None:
        console.print("[red]no trial completed[/]: no best parameters")
        return
    table = Table(title=f"best: trial {best.number}", title_justify="left")
    table.add_column("parameter", no_wrap=True)
    table.add_column("default", justify="right")
    table.add_column("best", justify="right")
    for p in spec.params:
        value = best.params[p.name]
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        table.add_row(p.name, str(p.default), text)
    console.print(table)
    if held is None:
        return
    table = Table(title="held-back worlds: mean ± 95 % CI", title_justify="left")
    for col in ("quantity", "defaults", "best", "best − defaults [95 % CI]"):
        table.add_column(col, justify="right" if col != "quantity" else "left")
    for name, row in held.rows.items():
        fmt = fmt_rate if name == "success" else fmt_stat
        d = row["difference"]
        diff = "-" if d.get("mean") is None else f"{d['mean']:+.4g}"
        if d.get("ci95"):
            diff += f" [{d['ci95'][0]:+.4g}, {d['ci95'][1]:+.4g}]"
        table.add_row(row["label"], fmt(row["defaults"]), fmt(row["best"]), diff)
    console.print(table)


__all__ = ["tune"]
