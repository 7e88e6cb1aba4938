"""The benchmark report, rebuilt from a sweep directory's store alone.

``build_report(DIR)`` reads ``DIR/results.sqlite`` and writes

* ``DIR/summary.json``: per suite and method the number of trials, the status counts,
  the success rate with its 95 % Wilson score interval, and for every numeric metric and
  timing the mean, the sample standard deviation, ``n`` and the 95 % confidence interval
  of the mean, over the completed trials (status not ``error``) and, separately, over the
  successful ones; plus the suite's comparisons with the paper;
* ``DIR/report.md``: per suite a table of the methods, then the suite's own section
  (:attr:`~hinav.bench.suite.Suite.report`: for the paper suites the paper's table in its
  layout with our figures as mean ± 95 % CI beside the paper's numbers), then the relative
  changes the paper quotes (:attr:`~hinav.bench.suite.Suite.comparisons`), computed from
  our results beside the paper's, each with a plain sentence when ours differ in direction
  or by a big gap (the verdicts of :func:`~hinav.bench.tables.compare`);
* ``DIR/figures/*.png``: the suite's figures (:attr:`~hinav.bench.suite.Suite.figures`,
  the analogues of Figs. 12–15, 19, 21 and 22 for the paper suites; the driven paths for
  the others), or a note where their data is absent;
* with ``measurements=PATH``, the measured figures of the store merged into ``PATH``
  (:mod:`hinav.bench.measurements`; ``hinav report DIR --measurements
  docs/measurements.md``).

The report asks each suite for its parts and never branches on a suite's name. Averages
follow the paper where it says what it averages: the mean path length of Table 2 is over
the *successful* trials (a failed episode's path stops early), IAE of Table 3 over all
completed episodes (the paper reports the PID's IAE although its run collided), scene
II's mean errors over all completed episodes. Confidence intervals and verdicts:
:mod:`hinav.bench.tables`.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

from hinav.bench.figures import Figure, suite_paths
from hinav.bench.measurements import existing_measurements, write_measurements
from hinav.bench.store import Store, TrialRecord, read_store
from hinav.bench.suite import GROUPS
from hinav.bench.suites import SUITES
from hinav.bench.tables import (
    Comparison,
    compare,
    fmt_rate,
    fmt_signed,
    fmt_stat,
    md_table,
    mean_ci,
    wilson,
)
from hinav.errors import InputError

SKIP_METRICS = frozenset({"seed", "success"})
TIMING_COLUMNS = (
    "control_ms_mean",
    "control_ms_p99",
    "control_ms_max",
    "deadline_overruns",
    "solve_ms_mean",
    "solve_ms_max",
)


def _numeric_keys(records: Sequence[TrialRecord], attr: str) -> list[str]:
    keys: set[str] = set()
    for r in records:
        for k, v in getattr(r, attr).items():
            if k in SKIP_METRICS or isinstance(v, bool):
                continue
            if isinstance(v, int | float):
                keys.add(k)
    return sorted(keys)


def _aggregate(records: Sequence[TrialRecord], attr: str) -> dict[str, dict[str, Any]]:
    return {
        k: mean_ci([getattr(r, attr).get(k) for r in records]) for k in _numeric_keys(records, attr)
    }


def summarize_method(records: Sequence[TrialRecord]) -> dict[str, Any]:
    """Aggregates of one method's trials (see the module docstring)."""
    completed = [r for r in records if r.status != "error"]
    ok = [r for r in completed if r.status == "succeeded"]
    counts = Counter(r.status for r in records)
    errors = [f"trial {r.trial}: {r.error}" for r in records if r.status == "error"]
    return {
        "config": records[0].config if records else {},
        "config_hash": sorted({r.config_hash for r in records}),
        "trials": len(records),
        "completed": len(completed),
        "status_counts": dict(sorted(counts.items())),
        "success_rate": wilson(len(ok), len(completed)),
        "metrics": _aggregate(completed, "metrics"),
        "metrics_successful": _aggregate(ok, "metrics"),
        "timings": _aggregate(completed, "timings"),
        "errors": errors[:20],
    }


def paper_comparisons(suite: str, summary: dict[str, Any]) -> list[Comparison]:
    """The relative changes the paper quotes for ``suite``, from our results (the suite's
    :attr:`~hinav.bench.suite.Suite.comparisons`; none for an unknown suite)."""
    hook = SUITES.get(suite).comparisons if suite in SUITES else None
    return [] if hook is None else hook(summary)


def _method_table(suite_name: str, summary: dict[str, Any]) -> list[str]:
    suite = SUITES.get(suite_name) if suite_name in SUITES else None
    methods = summary["methods"]
    keys = [k for k in (suite.metrics if suite else ("path_length_m",)) if k != "success"]
    for extra in ("path_length_m", "iae_x", "iae_y", "min_clearance_m"):
        if extra not in keys:
            keys.append(extra)
    timing_keys = [k for k in TIMING_COLUMNS if any(k in m["timings"] for m in methods.values())]
    header = ["method", "trials", "statuses", "success (95 % CI)", *keys, *timing_keys]
    rows = []
    for name, m in methods.items():
        statuses = ", ".join(f"{k} {v}" for k, v in m["status_counts"].items())
        row = [name, str(m["trials"]), statuses, fmt_rate(m["success_rate"])]
        row += [fmt_stat(m["metrics"].get(k)) for k in keys]
        row += [fmt_stat(m["timings"].get(k)) for k in timing_keys]
        rows.append(row)
    return md_table(header, rows)


# ============================================================================ the report


def summarize(store: Store) -> dict[str, Any]:
    """The ``summary.json`` dict of a store."""
    out: dict[str, Any] = {
        "ci": "95 % Student t interval of the mean over trials (mean ± t_0.975,n-1 s/sqrt(n)); "
        "success rate: 95 % Wilson score interval",
        "suites": {},
    }
    for suite in store.suites():
        records = store.records(suite)
        by_method: dict[str, list[TrialRecord]] = {}
        order = (
            [m.name for m in SUITES.get(suite).methods] if suite in SUITES else []
        )  # registry order first, then any other stored method
        for r in records:
            by_method.setdefault(r.method, []).append(r)
        names = [m for m in order if m in by_method] + sorted(set(by_method) - set(order))
        s: dict[str, Any] = {
            "description": SUITES.get(suite).description if suite in SUITES else "",
            "seeds": sorted({r.seed for r in records}),
            "trials": len(records),
            "methods": {m: summarize_method(by_method[m]) for m in names},
        }
        s["comparisons"] = [c.as_dict() for c in paper_comparisons(suite, s)]
        out["suites"][suite] = s
    return out


TUNE_DEFINITION = "tune.json"
"""The file that marks a ``hinav tune`` study's directory (:mod:`hinav.tune.study`)."""


def build_report(
    out_dir: str | FsPath,
    *,
    figures: bool = True,
    measurements: str | FsPath | None = None,
) -> tuple[dict[str, Any], FsPath]:
    """Write ``summary.json``, ``report.md`` and the figures of a sweep directory.

    Args:
        out_dir: The sweep directory (holding ``results.sqlite``).
        figures: Draw the figures (``False``: tables only).
        measurements: Also merge the store's measured figures into this markdown file
            (:func:`~hinav.bench.measurements.write_measurements`), or ``None``.

    Returns:
        ``(summary dict, path of report.md)``.

    Raises:
        InputError: No store in ``out_dir``, or a ``hinav tune`` study's directory (its
            own report.md would be overwritten).
    """
    out = FsPath(out_dir)
    if (out / TUNE_DEFINITION).is_file():
        raise InputError(
            "holds a hinav tune study, whose report.md `hinav tune --resume` rewrites",
            source=out,
        )
    if measurements is not None:
        existing_measurements(measurements)  # before anything is written
    with read_store(out) as store:
        summary = summarize(store)
        figs: list[Figure] = []
        if figures:
            figs = _draw(store, out / "figures", summary)
        if measurements is not None:
            records = {suite: store.records(suite) for suite in summary["suites"]}
            write_measurements(measurements, summary, records, out)
    summary["figures"] = [
        {
            "key": f.key,
            "suite": f.suite,
            "title": f.title,
            "path": None if f.path is None else str(f.path.relative_to(out)),
            "note": f.note,
        }
        for f in figs
    ]
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=False) + "\n")
    report = out / "report.md"
    report.write_text("\n".join(_markdown(out, summary, figs)) + "\n")
    return summary, report


def _figure_order(present: Sequence[str]) -> list[str]:
    """The suites in the order their figures are drawn: the suites of the groups in the
    groups' order (the paper's order), then the others by name."""
    grouped = [n for g in GROUPS.names() for n in GROUPS.get(g)]
    first = [n for n in dict.fromkeys(grouped) if n in present]
    return first + sorted(set(present) - set(first))


def _skipped(key: str, title: str, suite: str, exc: Exception) -> Figure:
    note = f"skipped: drawing failed ({type(exc).__name__}: {exc})."
    return Figure(key, title, suite, None, note)


def _draw(store: Store, fig_dir: FsPath, summary: dict[str, Any]) -> list[Figure]:
    figs: list[Figure] = []
    for suite in _figure_order(list(summary["suites"])):
        own = SUITES.get(suite).figures if suite in SUITES else ()
        for fn in own:
            try:
                figs.append(fn(store, fig_dir))
            except Exception as exc:  # a figure must never sink the report
                figs.append(_skipped(fn.__name__, fn.__doc__ or "", suite, exc))
        if not own:  # the driven paths of every stored method
            try:
                methods = list(summary["suites"][suite]["methods"])
                figs.append(suite_paths(store, fig_dir, suite, methods))
            except Exception as exc:
                figs.append(_skipped(f"paths_{suite}", "driven paths", suite, exc))
    return figs


def _markdown(out: FsPath, summary: dict[str, Any], figs: list[Figure]) -> list[str]:
    n = sum(s["trials"] for s in summary["suites"].values())
    lines = [
        "# hinav benchmark report",
        "",
        f"Built from `{out / 'results.sqlite'}` alone ({n} trials). Reproduces the experiments "
        "of Wang et al., Sensors 2025, 25(7), 2014, §4, on our own seeded random worlds: "
        "compare shape and direction, not absolute numbers.",
        "",
        "Values are mean ± half-width of the 95 % confidence interval of the mean (Student t "
        "over trials; n = trials averaged); success rates with their 95 % Wilson interval "
        "in brackets. Timings are wall-clock and machine dependent.",
    ]
    if not summary["suites"]:
        lines += ["", "The store holds no trials."]
    for suite, s in summary["suites"].items():
        lines += ["", f"## {suite}", ""]
        if s["description"]:
            lines += [s["description"], ""]
        lines += [f"Seeds: {', '.join(map(str, s['seeds']))}; {s['trials']} trials.", ""]
        lines += _method_table(suite, s)
        errs = [(m, e) for m, d in s["methods"].items() for e in d["errors"]]
        if errs:
            lines += [
                "",
                f"{len(errs)} trial(s) raised (status `error`, not counted as episodes), e.g.:",
                "",
            ]
            lines += [f"- `{m}` {e}" for m, e in errs[:5]]
        lines.append("")
        hook = SUITES.get(suite).report if suite in SUITES else None
        if hook is not None:  # the suite's own section
            lines += hook(s)
        if s["comparisons"]:
            lines += ["", "Relative changes quoted by the paper, from our results:", ""]
            rows = [
                [
                    c["quantity"],
                    "–" if c["ours"] is None else fmt_signed(c["ours"], c["unit"]),
                    fmt_signed(c["paper"], c["unit"]),
                    c["verdict"],
                ]
                for c in s["comparisons"]
            ]
            lines += md_table(["quantity", "ours", "paper", "verdict"], rows)
            lines += [""]
            lines += [c["sentence"] for c in s["comparisons"] if c["verdict"] != "agrees"]
            agree = [c["quantity"] for c in s["comparisons"] if c["verdict"] == "agrees"]
            if agree:
                lines.append("In agreement with the paper: " + "; ".join(agree) + ".")
        suite_figs = [f for f in figs if f.suite == suite]
        if suite_figs:
            lines += ["", "### Figures", ""]
            for f in suite_figs:
                if f.path is None:
                    lines.append(f"- {f.title}: {f.note}")
                else:
                    rel = f.path.relative_to(out)
                    lines += [f"![{f.title}]({rel})", "", f"*{f.title}.* {f.note}", ""]
    return lines


__all__ = [
    "Comparison",
    "build_report",
    "compare",
    "fmt_rate",
    "fmt_stat",
    "mean_ci",
    "paper_comparisons",
    "summarize",
    "summarize_method",
    "wilson",
]
