"""``hinav bench`` and ``hinav report``: typer-compatible command functions.

Register them on the app with ``app.command("bench")(bench)`` and
``app.command("report")(report)``; ``suite_table()`` lists the suites for ``hinav list``.

Exit codes: ``bench`` exits 0 when every trial of the sweep ran and was stored, whatever
the episodes' outcomes (an episode that collides or times out is a *result* of the
benchmark, reported in the success rate, not a failure of the command); 1 when some
trials could not run (status ``error``: a missing planner or controller, a trial that
raised, a worker pool that broke down; ``--resume`` runs them again); 2 for invalid input
(an unknown suite, with the known ones listed; a directory that already holds results
without ``--resume``; bad option values; an unreachable ``--scheduler``; a suite whose
method turns the safety layer off, see :func:`hinav.bench.suite.require_safety`; a suite
whose public dataset is not installed, naming the extra to install, see
:func:`hinav.bench.suite.require_datasets`).
``report`` exits 0, or 2 when the directory holds no store.
"""

from __future__ import annotations

import os
from pathlib import Path as FsPath
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from hinav.bench.suites import suite_table
from hinav.config import MAX_SEED
from hinav.errors import EXIT_FAILED, EXIT_INVALID, EXIT_OK, InputError

console = Console()
err_console = Console(stderr=True)

MAX_TRIALS = 1_000_000
"""Most trials per suite ``hinav bench`` takes."""
MAX_JOBS = 256
"""Most worker processes ``hinav bench`` starts."""


def _fail(exc: InputError) -> typer.Exit:
    import sys

    print(f"hinav: error: {exc}", file=sys.stderr, flush=True)
    return typer.Exit(EXIT_INVALID)


def _fmt(stat: dict[str, Any] | None) -> str:
    from hinav.bench.report import fmt_stat

    return fmt_stat(stat, show_n=False)


def print_summary(summary: dict[str, Any]) -> None:
    """One table per suite, a column per method: trials, statuses, success rate and the
    suite's metrics of interest (mean ± 95 % CI half-width)."""
    from hinav.bench.suites import SUITES

    for name, s in summary["suites"].items():
        keys = [k for k in SUITES.get(name).metrics if k != "success"] if name in SUITES else []
        table = Table(title=f"{name}: mean ± 95 % CI", title_justify="left")
        table.add_column("", no_wrap=True)
        methods = list(s["methods"].items())
        for method, _ in methods:
            table.add_column(method, justify="right", overflow="fold")
        rows: list[list[str]] = [["trials"], ["statuses"], ["success"]]
        rows += [[k] for k in keys]
        for _, m in methods:
            rate = m["success_rate"]
            rows[0].append(str(m["trials"]))
            rows[1].append(", ".join(f"{k} {v}" for k, v in m["status_counts"].items()))
            rows[2].append(
                "-"
                if rate["value"] is None
                else f"{100 * rate['value']:.0f} % ({rate['k']}/{rate['n']})"
            )
            for row, k in zip(rows[3:], keys, strict=True):
                row.append(_fmt(m["metrics"].get(k)))
        for row in rows:
            table.add_row(*row)
        console.print(table)


def bench(
    suite: Annotated[
        str, typer.Argument(help="Suite to run, or `all` for the four paper suites (`hinav list`).")
    ],
    trials: Annotated[
        int | None, typer.Option(help="Trials per suite (default: the suite's own).")
    ] = None,
    episodes: Annotated[
        int | None, typer.Option(help="Same as --trials (the soak suite's episodes).")
    ] = None,
    worlds: Annotated[
        str | None,
        typer.Option(
            help="Worlds of a suite that takes a selection (same as SUITE[WORLDS]), e.g. "
            "barn: 0:300:6 or 3,7,12; mrpb: maze,office02."
        ),
    ] = None,
    methods: Annotated[
        str | None,
        typer.Option(
            help="Run only these methods: comma-separated names or globs from `hinav list "
            "SUITE`, e.g. improved-dwa+adaptive-mpc or 'improved-dwa+*'."
        ),
    ] = None,
    jobs: Annotated[
        int | None, typer.Option(help="Worker processes (default: the number of CPUs).")
    ] = None,
    seed: Annotated[
        int,
        typer.Option(
            min=0,
            max=MAX_SEED,
            help="Base seed (0 to 2**63 - 1); the same seed gives the same rows.",
        ),
    ] = 0,
    out: Annotated[
        FsPath | None, typer.Option(help="Sweep directory (default: out/bench/<suite>).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Finish the sweep stored in --out.")
    ] = False,
    scheduler: Annotated[
        str | None,
        typer.Option(help="Run on a dask cluster at this address (tcp://host:port)."),
    ] = None,
    keep_logs: Annotated[
        int, typer.Option(help="Keep the per-cycle logs of the first K trials of each method.")
    ] = 2,
    progress: Annotated[bool, typer.Option(help="Show the progress bar.")] = True,
    write_report: Annotated[
        bool, typer.Option("--report/--no-report", help="Write summary.json, report.md, figures.")
    ] = True,
    params: Annotated[
        FsPath | None,
        typer.Option(
            help="Merge a parameter overlay (planner:/controller: sections, e.g. the best.yaml "
            "of `hinav tune`) into every method whose planner or controller it is for."
        ),
    ] = None,
) -> None:
    """Run a benchmark suite into DIR/results.sqlite, then write its report.

    barn and mrpb read the public datasets: pip install 'hinav\\[benchmarks]' (`hinav list`
    shows which are installed and where; HINAV_DATA_DIR overrides).

    Exit 0 when every trial ran and was stored, whatever the episodes' outcomes (a
    collision or a timeout is a result, counted in the success rate); 1 when some trials
    could not run (--resume retries them); 2 for invalid input; 143 when stopped by
    SIGTERM (--resume finishes the sweep).
    """
    from hinav.bench.report import build_report, summarize
    from hinav.bench.runner import run_suite
    from hinav.bench.store import read_store
    from hinav.bench.suite import require_datasets, require_safety
    from hinav.bench.suites import resolve_suites, select_methods

    try:
        if episodes is not None:
            if trials is not None and trials != episodes:
                raise InputError("give --trials or --episodes, not both", field="--episodes")
            trials = episodes
        for name, value, most in (("--trials", trials, MAX_TRIALS), ("--jobs", jobs, MAX_JOBS)):
            if value is not None and value > most:  # planning them alone would take ages
                raise InputError(f"must be at most {most}, got {value}", field=name)
        require_datasets(resolve_suites(suite))  # before a selection reads the data
        suites = resolve_suites(suite if worlds is None else f"{suite}[{worlds}]")
        if methods is not None:
            suites = select_methods(suites, methods)
        if params is not None:
            from hinav.bench.suite import apply_overlay
            from hinav.scenario.overlay import load_overlay

            suites, took = apply_overlay(suites, load_overlay(params))
            console.print(
                f"--params {params}: merged into {', '.join(took)}", soft_wrap=True, markup=False
            )
        require_safety(suites, seed if isinstance(seed, int) and seed >= 0 else 0)
        out_dir = out if out is not None else FsPath("out") / "bench" / suite
        result = run_suite(  # SIGTERM unwinds as Ctrl-C does (hinav.cli.main)
            suites,
            trials=trials,
            jobs=jobs if jobs is not None else max(os.cpu_count() or 1, 1),
            seed=seed,
            out_dir=out_dir,
            resume=resume,
            scheduler=scheduler,
            progress=progress,
            keep_logs=keep_logs,
        )
        if write_report:
            summary, report_path = build_report(out_dir)
        else:
            with read_store(out_dir) as store:
                summary = summarize(store)
            report_path = None
    except InputError as exc:
        raise _fail(exc) from None
    print_summary({"suites": {k: v for k, v in summary["suites"].items() if k in result.suites}})
    console.print(
        f"{result.ran} trials run, {result.skipped} already stored, {result.errors} errors, "
        f"{result.failed} episodes not succeeded, in {result.wall_s:.1f} s"
    )
    written = [str(result.store_path)]
    if report_path is not None:
        written += [str(out_dir / "summary.json"), str(report_path)]
    console.print("wrote " + ", ".join(written))
    if not result.complete:
        console.print("[red]some trials did not run[/] (see `error` rows; --resume retries them)")
        raise typer.Exit(EXIT_FAILED)
    raise typer.Exit(EXIT_OK)


def report(
    directory: Annotated[
        FsPath, typer.Argument(help="A sweep directory (holding results.sqlite).")
    ],
    figures: Annotated[bool, typer.Option(help="Draw the figures.")] = True,
    measurements: Annotated[
        FsPath | None,
        typer.Option(
            help="Also merge the measured figures (timings, success rates, metrics) of the "
            "store's suites into this markdown file, e.g. docs/measurements.md; the sections "
            "of other suites already in it are kept, DIR/perf.json is added if present."
        ),
    ] = None,
) -> None:
    """Rebuild summary.json, report.md and the figures from DIR/results.sqlite alone."""
    from hinav.bench.report import build_report

    try:
        summary, path = build_report(directory, figures=figures, measurements=measurements)
    except InputError as exc:
        raise _fail(exc) from None
    print_summary(summary)
    written = [str(directory / "summary.json"), str(path)]
    if measurements is not None:
        written.append(str(measurements))
    console.print("wrote " + ", ".join(written))
    raise typer.Exit(EXIT_OK)


__all__ = ["bench", "print_summary", "report", "suite_table"]
