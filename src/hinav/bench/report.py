"""The benchmark report, rebuilt from a sweep directory's store alone.

``build_report(DIR)`` reads ``DIR/results.sqlite`` and writes

* ``DIR/summary.json``: per suite and method the number of trials, the status counts,
  the success rate with its 95 % Wilson score interval, and for every numeric metric and
  timing the mean, the sample standard deviation, ``n`` and the 95 % confidence interval
  of the mean, over the completed trials (status not ``error``) and, separately, over the
  successful ones; plus the comparisons with the paper (below);
* ``DIR/report.md``: per suite a table of the methods; the paper's Table 2 (§4.1) and
  Table 3 (§4.2) in the paper's layout with our figures as mean ± 95 % CI beside the
  paper's numbers; the relative changes the paper quotes, computed from our results beside
  the paper's, each with a plain sentence when ours differ in direction or by a big gap;
* ``DIR/figures/*.png``: the analogues of Figs. 12–15, 19, 21 and 22 (see
  :mod:`hinav.bench.figures`), or a note where their data is absent.

Confidence intervals: for a metric with values ``x_1..x_n`` over trials, the 95 %
interval of the mean is ``mean ± t_{0.975, n-1} s / sqrt(n)`` (Student t, ``s`` the sample
standard deviation with ``n - 1`` degrees of freedom); it needs ``n >= 2`` and treats
trials as independent draws of the world generator. Success rates use the Wilson score
interval (a t interval on 0/1 outcomes misbehaves near 0 % and 100 %).

Averages follow the paper where it says what it averages: the mean path length of
Table 2 is over the *successful* trials (a failed episode's path stops early), IAE of
Table 3 over all completed episodes (the paper reports the PID's IAE although its run
collided), scene II's mean errors over all completed episodes.

Comparison verdicts (for each relative change the paper quotes, signed so that a
reduction is negative): ``opposite`` when ours has the other sign (and is not within
1 % / 1 pp / 0.1 m of zero), ``smaller`` / ``larger`` when ours is below half / above
twice the paper's magnitude, ``agrees`` otherwise, ``missing`` when a method has no data.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from hinav.bench.figures import FIGURES, Figure, suite_paths
from hinav.bench.store import Store, TrialRecord, read_store
from hinav.bench.suites import SUITES

Z95 = 1.959963984540054  # standard normal 0.975 quantile

# The paper's numbers (Wang et al. 2025, Tables 2 and 3, §4.2 and §4.3.2).
PAPER_TABLE2 = {
    "dwa+adaptive-mpc": {"path_length_m": 111.9768, "success_pct": 60.0},
    "improved-dwa+adaptive-mpc": {"path_length_m": 103.3942, "success_pct": 95.0},
}
PAPER_TABLE3 = {
    "improved-dwa+pid": {"iae_x": 25.5889, "iae_y": 30.0039},
    "improved-dwa+mpc": {"iae_x": 20.4195, "iae_y": 27.4022},
    "improved-dwa+adaptive-mpc": {"iae_x": 11.2496, "iae_y": 15.2733},
}
PAPER_SOLVE_CHANGE_PCT = {"solve_ms_max": -36.6, "solve_ms_mean": -23.5}
PAPER_SCENE2 = {
    "dwa+pid": {"mean_error_x": 0.113, "mean_error_y": 0.109},
    "improved-dwa+adaptive-mpc": {"mean_error_x": 0.011, "mean_error_y": 0.017},
}
PAPER_SCENE2_CHANGE_PCT = {"mean_error_x": -90.26, "mean_error_y": -84.40}

TABLE2_ROWS = (
    ("dwa+adaptive-mpc", "Traditional DWA"),
    ("improved-dwa+adaptive-mpc", "Proposed DWA"),
)
TABLE3_ROWS = (
    ("improved-dwa+pid", "PID + DWA"),
    ("improved-dwa+mpc", "MPC + DWA"),
    ("improved-dwa+adaptive-mpc", "Proposed MPC + DWA"),
)
SKIP_METRICS = frozenset({"seed", "success"})
TIMING_COLUMNS = ("control_ms_mean", "solve_ms_mean", "solve_ms_max")


# ============================================================================ statistics


def mean_ci(values: Sequence[float | int | None]) -> dict[str, Any]:
    """Mean, sample std, ``n`` and the 95 % Student-t interval of the mean of the finite values.

    Returns:
        ``{"mean", "std", "n", "ci95": [lo, hi], "half_width"}``; ``mean`` is ``None`` for
        ``n = 0``, ``std``, ``ci95`` and ``half_width`` are ``None`` for ``n < 2``.
    """
    from scipy import stats

    v = np.array([float(x) for x in values if x is not None and math.isfinite(float(x))])
    n = len(v)
    out: dict[str, Any] = {"mean": None, "std": None, "n": n, "ci95": None, "half_width": None}
    if n == 0:
        return out
    out["mean"] = float(np.mean(v))
    if n >= 2:
        std = float(np.std(v, ddof=1))
        half = float(stats.t.ppf(0.975, n - 1)) * std / math.sqrt(n)
        out.update(std=std, half_width=half, ci95=[out["mean"] - half, out["mean"] + half])
    return out


def wilson(successes: int, n: int) -> dict[str, Any]:
    """Success rate ``k / n`` with its 95 % Wilson score interval."""
    if n == 0:
        return {"value": None, "k": 0, "n": 0, "ci95": None}
    p = successes / n
    denom = 1.0 + Z95**2 / n
    centre = (p + Z95**2 / (2 * n)) / denom
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / denom
    return {
        "value": p,
        "k": successes,
        "n": n,
        "ci95": [max(0.0, centre - half), min(1.0, centre + half)],
    }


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


# ============================================================================ comparisons


@dataclass
class Comparison:
    """One quantity the paper quotes, ours beside the paper's.

    Attributes:
        suite: Suite it comes from.
        quantity: What is compared (a phrase).
        ours: Our value (signed; a reduction is negative), or ``None``.
        paper: The paper's value.
        unit: ``"%"``, ``"pp"`` or ``"m"``.
        verdict: ``agrees``, ``opposite``, ``smaller``, ``larger`` or ``missing``.
        sentence: A plain sentence for the report.
    """

    suite: str
    quantity: str
    ours: float | None
    paper: float
    unit: str
    verdict: str
    sentence: str

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


_ZERO_BAND = {"%": 1.0, "pp": 1.0, "m": 0.1}


def _fmt_signed(x: float, unit: str) -> str:
    return f"{x:+.1f} {unit}" if unit != "m" else f"{x:+.2f} m"


def compare(
    suite: str, quantity: str, ours: float | None, paper: float, unit: str, missing: str = ""
) -> Comparison:
    """Judge our signed change against the paper's (module docstring) and say it in words."""
    p = _fmt_signed(paper, unit)
    if ours is None or not math.isfinite(ours):
        why = f" ({missing})" if missing else ""
        return Comparison(
            suite,
            quantity,
            None,
            paper,
            unit,
            "missing",
            f"{quantity}: no result of ours{why}; the paper reports {p}.",
        )
    o = _fmt_signed(ours, unit)
    if abs(ours) >= _ZERO_BAND[unit] and math.copysign(1.0, ours) != math.copysign(1.0, paper):
        verdict = "opposite"
        text = (
            f"Unlike the paper, {quantity} is {o} in our results, where the paper reports "
            f"{p}: the effect goes the other way."
        )
    elif abs(ours) < 0.5 * abs(paper):
        verdict = "smaller"
        text = f"Our {quantity} ({o}) is much smaller than the paper's ({p})" + (
            ": we see practically no effect." if abs(ours) < _ZERO_BAND[unit] else "."
        )
    elif abs(ours) > 2.0 * abs(paper):
        verdict = "larger"
        text = f"Our {quantity} ({o}) is much larger than the paper's ({p})."
    else:
        verdict = "agrees"
        text = f"Our {quantity} ({o}) agrees with the paper's ({p}) in direction and size."
    return Comparison(suite, quantity, ours, paper, unit, verdict, text)


def _mean(summary: dict[str, Any], method: str, key: str, *, attr: str = "metrics") -> float | None:
    m = summary.get("methods", {}).get(method)
    if m is None:
        return None
    stat = m.get(attr, {}).get(key)
    return None if stat is None else stat.get("mean")


def _pct_change(new: float | None, base: float | None) -> float | None:
    if new is None or base is None or base == 0:
        return None
    return 100.0 * (new - base) / base


def _missing(summary: dict[str, Any], methods: Sequence[str]) -> str:
    have = summary.get("methods", {})
    gone = [m for m in methods if m not in have or not have[m]["completed"]]
    return "no completed trials of " + ", ".join(gone) if gone else "metric not recorded"


def paper_comparisons(suite: str, summary: dict[str, Any]) -> list[Comparison]:
    """The relative changes the paper quotes for ``suite``, from our results."""
    out: list[Comparison] = []
    if suite == "paper-planning":
        std, imp = "dwa+adaptive-mpc", "improved-dwa+adaptive-mpc"
        a = _mean(summary, std, "path_length_m", attr="metrics_successful")
        b = _mean(summary, imp, "path_length_m", attr="metrics_successful")
        diff = None if a is None or b is None else b - a
        out.append(
            compare(
                suite,
                "mean path length change, proposed - traditional DWA",
                diff,
                -8.5826,
                "m",
                _missing(summary, (std, imp)),
            )
        )
        ra = summary.get("methods", {}).get(std, {}).get("success_rate", {}).get("value")
        rb = summary.get("methods", {}).get(imp, {}).get("success_rate", {}).get("value")
        dpp = None if ra is None or rb is None else 100.0 * (rb - ra)
        out.append(
            compare(
                suite,
                "success rate change, proposed - traditional DWA",
                dpp,
                35.0,
                "pp",
                _missing(summary, (std, imp)),
            )
        )
    elif suite == "paper-tracking":
        pid, mpc, amp = (m for m, _ in TABLE3_ROWS)
        for base, name, paper in (
            (mpc, "standard MPC", (-44.91, -44.26)),
            (pid, "PID", (-56.04, -49.10)),
        ):
            for axis, p in zip(("x", "y"), paper, strict=True):
                ch = _pct_change(
                    _mean(summary, amp, f"iae_{axis}"), _mean(summary, base, f"iae_{axis}")
                )
                out.append(
                    compare(
                        suite,
                        f"IAE-{axis} change, proposed MPC vs {name}",
                        ch,
                        p,
                        "%",
                        _missing(summary, (amp, base)),
                    )
                )
        for key, p in PAPER_SOLVE_CHANGE_PCT.items():
            ch = _pct_change(
                _mean(summary, amp, key, attr="timings"), _mean(summary, mpc, key, attr="timings")
            )
            what = "maximum" if key.endswith("max") else "mean"
            out.append(
                compare(
                    suite,
                    f"{what} MPC solve time change, proposed vs standard MPC",
                    ch,
                    p,
                    "%",
                    _missing(summary, (amp, mpc)),
                )
            )
    elif suite == "scene-2":
        base, prop = "dwa+pid", "improved-dwa+adaptive-mpc"
        for key, p in PAPER_SCENE2_CHANGE_PCT.items():
            ch = _pct_change(_mean(summary, prop, key), _mean(summary, base, key))
            axis = key[-1]
            out.append(
                compare(
                    suite,
                    f"scene II mean tracking error {axis} change, full stack vs dwa+pid",
                    ch,
                    p,
                    "%",
                    _missing(summary, (prop, base)),
                )
            )
    return out


# ============================================================================ formatting


def _decimals(x: float) -> int:
    ax = abs(x)
    return 3 if ax < 10 else 2 if ax < 100 else 1


def fmt_stat(stat: dict[str, Any] | None, *, show_n: bool = True) -> str:
    """``mean ± half-width (n=..)`` of a :func:`mean_ci` dict; ``–`` without data.

    Both numbers get the same decimals: 3 below 10, 2 below 100, else 1.
    """
    if stat is None or stat.get("mean") is None:
        return "–"
    d = _decimals(stat["mean"])
    text = f"{stat['mean']:.{d}f}"
    if stat.get("half_width") is not None:
        text += f" ± {stat['half_width']:.{d}f}"
    return f"{text} (n={stat['n']})" if show_n else text


def fmt_rate(rate: dict[str, Any] | None) -> str:
    """``62 % (12/20) [41, 79]`` of a :func:`wilson` dict."""
    if rate is None or rate.get("value") is None:
        return "–"
    lo, hi = rate["ci95"]
    return f"{100 * rate['value']:.0f} % ({rate['k']}/{rate['n']}) [{100 * lo:.0f}, {100 * hi:.0f}]"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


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
    return _table(header, rows)


def _num(x: float | None, digits: int = 4) -> str:
    return "–" if x is None else f"{x:.{digits}g}"


def _table2(summary: dict[str, Any]) -> list[str]:
    methods = summary["methods"]
    header = ["", *[f"{label} ({who})" for _, label in TABLE2_ROWS for who in ("ours", "paper")]]
    length_row, success_row = ["Average path length (m)"], ["Success rate (%)"]
    for key, _ in TABLE2_ROWS:
        m = methods.get(key)
        length_row += [
            fmt_stat(m["metrics_successful"].get("path_length_m")) if m else "–",
            f"{PAPER_TABLE2[key]['path_length_m']:.4f}",
        ]
        success_row += [
            fmt_rate(m["success_rate"]) if m else "–",
            f"{PAPER_TABLE2[key]['success_pct']:.0f}",
        ]
    lines = ["### Table 2 (paper §4.1): average path length and success rate", ""]
    lines += _table(header, [length_row, success_row])
    lines += [
        "",
        "Path length: mean over the successful trials ± 95 % CI; success rate with "
        "its 95 % Wilson interval. Methods: traditional = `dwa+adaptive-mpc`, proposed = "
        "`improved-dwa+adaptive-mpc`.",
    ]
    return lines


def _table3(summary: dict[str, Any]) -> list[str]:
    methods = summary["methods"]
    header = ["", "IAE-x (ours)", "IAE-x (paper)", "IAE-y (ours)", "IAE-y (paper)", "success"]
    rows = []
    for key, label in TABLE3_ROWS:
        m = methods.get(key)
        rows.append(
            [
                f"{label} (`{key}`)",
                fmt_stat(m["metrics"].get("iae_x")) if m else "–",
                f"{PAPER_TABLE3[key]['iae_x']:.4f}",
                fmt_stat(m["metrics"].get("iae_y")) if m else "–",
                f"{PAPER_TABLE3[key]['iae_y']:.4f}",
                fmt_rate(m["success_rate"]) if m else "–",
            ]
        )
    lines = ["### Table 3 (paper §4.2): IAE of the trackers behind the improved DWA [m·s]", ""]
    lines += _table(header, rows)
    lines += [
        "",
        "IAE over all completed episodes (an episode that collides integrates over a "
        "shorter time) ± 95 % CI, against the reference the tracker follows.",
    ]
    solve = []
    for key, label in (
        ("solve_ms_mean", "mean solve time [ms]"),
        ("solve_ms_max", "max solve time per trial [ms]"),
        ("np_mean", "mean prediction horizon Np"),
    ):
        attr = "metrics" if key.startswith("np") else "timings"
        a = methods.get("improved-dwa+mpc", {}).get(attr, {}).get(key)
        b = methods.get("improved-dwa+adaptive-mpc", {}).get(attr, {}).get(key)
        ch = _pct_change(b.get("mean") if b else None, a.get("mean") if a else None)
        paper = PAPER_SOLVE_CHANGE_PCT.get(key)
        solve.append(
            [
                label,
                fmt_stat(a),
                fmt_stat(b),
                "–" if ch is None else f"{ch:+.1f} %",
                "–" if paper is None else f"{paper:+.1f} %",
            ]
        )
    lines += ["", "MPC computation (Fig. 15):", ""]
    lines += _table(
        ["", "MPC Np=10 (ours)", "proposed MPC (ours)", "change (ours)", "change (paper)"], solve
    )
    return lines


def _scene2_table(summary: dict[str, Any]) -> list[str]:
    methods = summary["methods"]
    header = [
        "",
        "dwa+pid (ours)",
        "baseline (paper)",
        "full stack (ours)",
        "proposed (paper)",
        "change (ours)",
        "change (paper)",
    ]
    rows = []
    for key in ("mean_error_x", "mean_error_y", "mean_error_x_global", "mean_error_y_global"):
        a = methods.get("dwa+pid", {}).get("metrics", {}).get(key)
        b = methods.get("improved-dwa+adaptive-mpc", {}).get("metrics", {}).get(key)
        ch = _pct_change(b.get("mean") if b else None, a.get("mean") if a else None)
        paper = PAPER_SCENE2_CHANGE_PCT.get(key)
        rows.append(
            [
                f"{key} [m]",
                fmt_stat(a),
                _num(PAPER_SCENE2["dwa+pid"].get(key)),
                fmt_stat(b),
                _num(PAPER_SCENE2["improved-dwa+adaptive-mpc"].get(key)),
                "–" if ch is None else f"{ch:+.1f} %",
                "–" if paper is None else f"{paper:+.2f} %",
            ]
        )
    lines = ["### Scene II (paper §4.3.2): mean tracking error", ""]
    lines += _table(header, rows)
    lines += [
        "",
        "`mean_error_*`: against the path the tracker follows (the paper's tracking "
        "error); `*_global`: against the global path (no paper number).",
    ]
    return lines


def _scene1_text(summary: dict[str, Any]) -> list[str]:
    lines = ["### Scene I (paper §4.3.1): through the gap", ""]
    for name, m in summary["methods"].items():
        stat = m["metrics"].get("through_gap")
        if stat is None or stat.get("mean") is None:
            lines.append(f"- `{name}`: no result.")
            continue
        k = round(stat["mean"] * stat["n"])
        lines.append(
            f"- `{name}` passed between the two obstacles in {k} of {stat['n']} completed trials."
        )
    prop = summary["methods"].get("improved-dwa+adaptive-mpc", {}).get("metrics", {})
    stat = prop.get("through_gap")
    if stat and stat.get("mean") is not None and stat["mean"] < 0.5:
        lines += [
            "",
            "Unlike the paper (where the robot passes between the two obstacles), our "
            "full stack mostly goes around them.",
        ]
    return lines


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


def build_report(out_dir: str | FsPath, *, figures: bool = True) -> tuple[dict[str, Any], FsPath]:
    """Write ``summary.json``, ``report.md`` and the figures of a sweep directory.

    Args:
        out_dir: The sweep directory (holding ``results.sqlite``).
        figures: Draw the figures (``False``: tables only).

    Returns:
        ``(summary dict, path of report.md)``.

    Raises:
        InputError: No store in ``out_dir``.
    """
    out = FsPath(out_dir)
    with read_store(out) as store:
        summary = summarize(store)
        figs: list[Figure] = []
        if figures:
            figs = _draw(store, out / "figures", summary)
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


def _draw(store: Store, fig_dir: FsPath, summary: dict[str, Any]) -> list[Figure]:
    figs: list[Figure] = []
    present = set(summary["suites"])
    paper_suites = {s for s, _ in FIGURES}
    for suite, fn in FIGURES:
        if suite not in present:
            continue
        try:
            figs.append(fn(store, fig_dir))
        except Exception as exc:  # a figure must never sink the report
            figs.append(
                Figure(
                    fn.__name__,
                    fn.__doc__ or "",
                    suite,
                    None,
                    f"skipped: drawing failed ({type(exc).__name__}: {exc}).",
                )
            )
    for suite in sorted(present - paper_suites):
        try:
            figs.append(
                suite_paths(store, fig_dir, suite, list(summary["suites"][suite]["methods"]))
            )
        except Exception as exc:
            figs.append(
                Figure(
                    f"paths_{suite}",
                    "driven paths",
                    suite,
                    None,
                    f"skipped: drawing failed ({type(exc).__name__}: {exc}).",
                )
            )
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
        if suite == "paper-planning":
            lines += _table2(s)
        elif suite == "paper-tracking":
            lines += _table3(s)
        elif suite == "scene-2":
            lines += _scene2_table(s)
        elif suite == "scene-1":
            lines += _scene1_text(s)
        hook = SUITES.get(suite).report if suite in SUITES else None
        if hook is not None:  # a suite's own section (the public benchmarks)
            lines += hook(s)
        if s["comparisons"]:
            lines += ["", "Relative changes quoted by the paper, from our results:", ""]
            rows = [
                [
                    c["quantity"],
                    "–" if c["ours"] is None else _fmt_signed(c["ours"], c["unit"]),
                    _fmt_signed(c["paper"], c["unit"]),
                    c["verdict"],
                ]
                for c in s["comparisons"]
            ]
            lines += _table(["quantity", "ours", "paper", "verdict"], rows)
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
