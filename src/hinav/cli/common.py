"""The command line's app, consoles, one-line errors and output-path checks."""

from __future__ import annotations

import json
import sys
from pathlib import Path as FsPath
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from hinav.errors import (
    EXIT_INVALID,
    InputError,
)

EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130

app = typer.Typer(
    name="hinav",
    help="Hierarchical local planning (improved DWA) and curvature-adaptive MPC for mobile "
    "robots. Exit codes: 0 success (bench: every trial ran), 1 the episode did not succeed "
    "(bench: some trials could not run), 2 invalid input (one line), 3 a bug in hinav, "
    "130/143 stopped by Ctrl-C/SIGTERM.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()
err_console = Console(stderr=True)


def _print_version(value: bool) -> None:
    if value:
        from hinav import __version__

        print(f"hinav {__version__}")
        raise typer.Exit(0)


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            callback=_print_version,
            is_eager=True,
            help="Print the installed hinav's version (the one results stores and "
            "metrics.json record) and exit.",
        ),
    ] = False,
) -> None:
    pass


def error_line(message: str) -> None:
    """Write one unwrapped line to stderr (rich would fold long paths)."""
    print(message, file=sys.stderr, flush=True)


def _fail_input(exc: InputError) -> None:
    error_line(f"hinav: error: {exc}")
    raise typer.Exit(EXIT_INVALID)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if value is None:
        return "-"
    return str(value)


def print_metrics(metrics: dict[str, Any], keys: list[str]) -> None:
    table = Table(title="episode metrics", show_header=True, header_style="bold")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for k in keys:
        if k in metrics:
            table.add_row(k, _fmt(metrics[k]))
    console.print(table)


SUMMARY_KEYS = [
    "status", "time_s", "path_length_m", "iae_x", "iae_y", "iae_x_global", "iae_y_global",
    "min_clearance_m", "avoidance_time_s",
]  # fmt: skip


def _require(module: str, extra: str, option: str) -> None:
    """Exit 2 with one line when an optional dependency is missing."""
    import importlib.util

    if importlib.util.find_spec(module) is None:
        _fail_input(
            InputError(f"needs the '{extra}' extra: pip install 'hinav[{extra}]'", field=option)
        )


RUN_OUTPUTS = (
    "metrics.json", "log.npz", "log.csv", "timing.npz", "trajectory.png", "trace.json",
    "episode.mp4", "episode.gif",
)  # fmt: skip
"""What ``hinav run`` writes into its directory (and removes there before writing)."""


def _clear_run_outputs(directory: FsPath) -> None:
    """Remove what an earlier ``hinav run`` wrote into ``directory`` (only that)."""
    directory.mkdir(parents=True, exist_ok=True)
    for name in RUN_OUTPUTS:
        (directory / name).unlink(missing_ok=True)


def _read_trace(path: FsPath, times: Any) -> list[dict[str, Any]] | None:
    """``trace.json`` beside a log, if any, checked to belong to that log (one entry per
    cycle, at the logged times); a damaged or foreign trace is an :class:`InputError`."""
    if not path.is_file():
        return None
    try:
        trace = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        reason = " ".join(str(exc).split())[:80]
        raise InputError(f"not a trace written by hinav run ({reason})", source=path) from None
    if not isinstance(trace, list) or not all(isinstance(e, dict) for e in trace):
        raise InputError("not a trace written by hinav run (a list of cycles)", source=path)
    stamps = [e.get("t") for e in trace]
    if len(stamps) != len(times) or any(
        not isinstance(a, int | float) or float(a) != float(b)
        for a, b in zip(stamps, times, strict=True)
    ):
        raise InputError(
            f"does not belong to the log beside it ({len(trace)} cycles, the log has "
            f"{len(times)}, or other times): re-run with --trace",
            source=path,
        )
    return trace
