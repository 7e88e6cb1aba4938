"""Measured figures (timings, success rates, tracking errors) as a generated markdown file.

Docstrings state contracts; what a run measured goes here, generated from a results store
and never typed by hand: ``hinav report DIR --measurements docs/measurements.md`` merges
the store's suites into the file. The file is made of blocks, one per suite (and one for
``DIR/perf.json`` when present, ``hinav perf --out DIR``), each between the markers
``<!-- begin: KEY -->`` and ``<!-- end: KEY -->``; a block is replaced when a store holding
the same suite is reported again, the other blocks are kept, so the file gathers the
figures of several sweeps. Blocks are ordered by key, ``perf`` last.

Per suite and method: the trials, the success rate (95 % Wilson interval), the simulated
time and control cycles of an episode, the wall time of a trial and per control cycle
(world generation, simulator, lidar, planning layer, tracker and logging), the planning
layer + tracker time per cycle (``control_ms``) and the MPC solve time, each as mean ±
95 % CI half-width over the completed trials (:func:`~hinav.bench.tables.mean_ci`); then the
suite's metrics of interest (:attr:`~hinav.bench.suite.Suite.metrics`). Each block names
the store, the hinav version, the seeds, the hosts and the date of the last trial.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

from hinav.bench.store import TrialRecord
from hinav.bench.suites import SUITES
from hinav.bench.tables import fmt_rate, fmt_stat, md_table, mean_ci
from hinav.errors import InputError
from hinav.io.outputs import writable_file

TITLE = "# Measured figures"
_BLOCK = re.compile(r"<!-- begin: (?P<key>[^>]+?) -->\n(?P<body>.*?)<!-- end: (?P=key) -->\n", re.S)
PERF_KEY = "perf"

TIMING_HEADER = (
    "method",
    "trials",
    "success (95 % CI)",
    "simulated time [s]",
    "cycles",
    "wall per trial [s]",
    "wall per cycle [ms]",
    "control per cycle [ms]",
    "MPC solve mean [ms]",
    "MPC solve max [ms]",
)


def _stat(records: Sequence[TrialRecord], get: Any) -> str:
    values = []
    for r in records:
        try:
            values.append(get(r))
        except (KeyError, TypeError, ZeroDivisionError):
            continue
    return fmt_stat(mean_ci(values), show_n=False)


def _per_cycle_ms(r: TrialRecord) -> float:
    return 1000.0 * float(r.timings["wall_s"]) / float(r.metrics["cycles"])


def suite_block(
    suite: str, summary: dict[str, Any], records: Sequence[TrialRecord], store: str
) -> list[str]:
    """The markdown lines of one suite's block (without the markers).

    Args:
        suite: Suite name.
        summary: The suite's ``summary.json`` entry (:func:`~hinav.bench.report.summarize`).
        records: The suite's stored trials.
        store: How to name the store (its path).
    """
    completed = [r for r in records if r.status != "error"]
    hosts = sorted({r.worker.rsplit(":", 1)[0] for r in records if r.worker})
    versions = sorted({r.hinav_version for r in records if r.hinav_version})
    last = max((r.finished_at for r in records if r.finished_at), default="")
    lines = [
        f"## {suite}",
        "",
        f"From `{store}`: hinav {', '.join(versions) or '?'}, seeds "
        f"{', '.join(map(str, summary['seeds']))}, {summary['trials']} trials, on "
        f"{', '.join(hosts) or '?'}, last trial {last[:10] or '?'}. Mean ± 95 % CI "
        "half-width over the completed trials; timings are wall-clock on that machine.",
        "",
    ]
    rows = []
    for name, m in summary["methods"].items():
        mine = [r for r in completed if r.method == name]
        rows.append(
            [
                f"`{name}`",
                str(m["trials"]),
                fmt_rate(m["success_rate"]),
                _stat(mine, lambda r: r.metrics["time_s"]),
                _stat(mine, lambda r: r.metrics["cycles"]),
                _stat(mine, lambda r: r.timings["wall_s"]),
                _stat(mine, _per_cycle_ms),
                _stat(mine, lambda r: r.timings["control_ms_mean"]),
                _stat(mine, lambda r: r.timings["solve_ms_mean"]),
                _stat(mine, lambda r: r.timings["solve_ms_max"]),
            ]
        )
    lines += md_table(TIMING_HEADER, rows)
    keys = [k for k in (SUITES.get(suite).metrics if suite in SUITES else ()) if k != "success"]
    if keys:
        rows = [
            [f"`{name}`", *[fmt_stat(m["metrics"].get(k), show_n=False) for k in keys]]
            for name, m in summary["methods"].items()
        ]
        lines += ["", "The suite's metrics of interest:", ""]
        lines += md_table(["method", *keys], rows)
    return lines


def perf_block(perf: Any, source: str) -> list[str]:
    """The markdown lines of the ``hinav perf`` block from ``perf.json``'s records (a list)."""
    records = perf if isinstance(perf, list) else []
    lines = [
        "## hinav perf",
        "",
        f"From `{source}`: medians over repetitions; ratio = reference median / median, "
        "measured in the same run.",
        "",
    ]
    header = ["name", "median [ms]", "p99 [ms]", "reference median [ms]", "ratio"]

    def cell(x: Any) -> str:
        return "–" if not isinstance(x, int | float) else f"{x:.4g}"

    rows = [
        [
            f"`{r.get('name', '?')}`",
            cell(r.get("median_ms")),
            cell(r.get("p99_ms")),
            cell(r.get("reference_median_ms")),
            cell(r.get("ratio")),
        ]
        for r in records
        if isinstance(r, dict)
    ]
    return lines + md_table(header, rows)


def merge(existing: str, blocks: dict[str, list[str]]) -> str:
    """``existing`` (a measurements file's text, or ``""``) with ``blocks`` put in place."""
    kept = {m["key"]: m["body"].rstrip("\n").split("\n") for m in _BLOCK.finditer(existing)}
    kept.update(blocks)
    order = sorted(kept, key=lambda k: (k == PERF_KEY, k))
    out = [
        TITLE,
        "",
        "Generated by `hinav report DIR --measurements docs/measurements.md` from the results "
        "stores named in each section (`hinav perf --out DIR` adds the perf section); do not "
        "edit by hand. Reporting another store replaces the sections of its suites and keeps "
        "the others.",
        "",
    ]
    for key in order:
        out += [f"<!-- begin: {key} -->", *kept[key], f"<!-- end: {key} -->", ""]
    return "\n".join(out)


def existing_measurements(path: str | FsPath) -> str:
    """The text of the measurements file ``path`` (``""`` when absent), checked to be one
    hinav generated and that can be rewritten: a user's own file is never overwritten.

    Raises:
        InputError: ``path`` is a directory, not a UTF-8 file hinav wrote (its title, balanced
            section markers), or cannot be written.
    """
    target = FsPath(path)
    option = "--measurements"
    if target.is_dir():
        raise InputError("is a directory, not a file", source=target, field=option)
    text = ""
    try:
        if target.exists():
            text = target.read_text(encoding="utf-8")
            begins = text.count("<!-- begin: ")
            if (
                not text.startswith(TITLE)
                or begins != len(_BLOCK.findall(text))
                or (begins != text.count("<!-- end: "))
            ):
                raise InputError(
                    f"is not a measurements file written by hinav (it starts with {TITLE!r} "
                    "and holds only its sections): refusing to overwrite it",
                    source=target,
                    field=option,
                )
    except UnicodeDecodeError:
        raise InputError(
            "is not a measurements file written by hinav (not UTF-8 text)",
            source=target,
            field=option,
        ) from None
    except OSError as exc:
        raise InputError(
            f"cannot read this file ({exc.strerror or exc})", source=target, field=option
        ) from None
    writable_file(target, option)
    return text


def write_measurements(
    path: str | FsPath,
    summary: dict[str, Any],
    records: dict[str, list[TrialRecord]],
    out_dir: str | FsPath,
) -> FsPath:
    """Merge the measured figures of a store into the markdown file ``path``.

    Args:
        path: The measurements file (created if absent).
        summary: The store's ``summary.json`` dict.
        records: The stored trials by suite.
        out_dir: The sweep directory (named in the blocks; its ``perf.json`` is added).

    Returns:
        ``path``.
    """
    target = FsPath(path)
    source = FsPath(out_dir)
    blocks = {
        suite: suite_block(suite, s, records.get(suite, []), str(source / "results.sqlite"))
        for suite, s in summary["suites"].items()
    }
    perf = source / "perf.json"
    if perf.is_file():
        blocks[PERF_KEY] = perf_block(json.loads(perf.read_text()), str(perf))
    existing = existing_measurements(target)
    try:
        target.write_text(merge(existing, blocks), encoding="utf-8")
    except OSError as exc:
        raise InputError(
            f"cannot write this file ({exc.strerror or exc})", source=target, field="--measurements"
        ) from None
    return target


__all__ = ["merge", "perf_block", "suite_block", "write_measurements"]
