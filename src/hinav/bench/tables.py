"""Statistics, verdicts and markdown cells of the benchmark report (shared by every suite).

Confidence intervals: for a metric with values ``x_1..x_n`` over trials, the 95 %
interval of the mean is ``mean ± t_{0.975, n-1} s / sqrt(n)`` (Student t, ``s`` the sample
standard deviation with ``n - 1`` degrees of freedom); it needs ``n >= 2`` and treats
trials as independent draws of the world generator. Success rates use the Wilson score
interval (a t interval on 0/1 outcomes misbehaves near 0 % and 100 %).

Comparison verdicts (for each relative change the paper quotes, signed so that a
reduction is negative): ``opposite`` when ours has the other sign (and is not within
1 % / 1 pp / 0.1 m of zero), ``smaller`` / ``larger`` when ours is below half / above
twice the paper's magnitude, ``agrees`` otherwise, ``missing`` when a method has no data.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

Z95 = 1.959963984540054  # standard normal 0.975 quantile


# ============================================================================ statistics


def mean_ci(values: Sequence[float | int | None]) -> dict[str, Any]:
    """Mean, sample std, ``n`` and the 95 % Student-t interval of the mean of the finite values.

    Returns:
        ``{"mean", "std", "n", "ci95": [lo, hi], "half_width", "median"}``; ``mean`` and
        ``median`` are ``None`` for ``n = 0``, ``std``, ``ci95`` and ``half_width`` are
        ``None`` for ``n < 2``.
    """
    from scipy import stats

    v = np.array([float(x) for x in values if x is not None and math.isfinite(float(x))])
    n = len(v)
    out: dict[str, Any] = {
        "mean": None, "std": None, "n": n, "ci95": None, "half_width": None, "median": None,
    }  # fmt: skip
    if n == 0:
        return out
    out["mean"] = float(np.mean(v))
    out["median"] = float(np.median(v))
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


def fmt_signed(x: float, unit: str) -> str:
    """``x`` with its sign and ``unit`` (``+1.0 %``, ``-8.58 m``)."""
    return f"{x:+.1f} {unit}" if unit != "m" else f"{x:+.2f} m"


def compare(
    suite: str, quantity: str, ours: float | None, paper: float, unit: str, missing: str = ""
) -> Comparison:
    """Judge our signed change against the paper's (module docstring) and say it in words."""
    p = fmt_signed(paper, unit)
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
    o = fmt_signed(ours, unit)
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


def mean_of(
    summary: dict[str, Any], method: str, key: str, *, attr: str = "metrics"
) -> float | None:
    m = summary.get("methods", {}).get(method)
    if m is None:
        return None
    stat = m.get(attr, {}).get(key)
    return None if stat is None else stat.get("mean")


def pct_change(new: float | None, base: float | None) -> float | None:
    """``100 (new - base) / base`` [%], or ``None`` without both or for ``base = 0``."""
    if new is None or base is None or base == 0:
        return None
    return 100.0 * (new - base) / base


def missing_note(summary: dict[str, Any], methods: Sequence[str]) -> str:
    """Why a comparison of ``methods`` has no value (for :func:`compare`)."""
    have = summary.get("methods", {})
    gone = [m for m in methods if m not in have or not have[m]["completed"]]
    return "no completed trials of " + ", ".join(gone) if gone else "metric not recorded"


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


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A markdown table's lines."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def num(x: float | None, digits: int = 4) -> str:
    """``x`` with ``digits`` significant digits, ``–`` for ``None``."""
    return "–" if x is None else f"{x:.{digits}g}"


def stat_mean(m: dict[str, Any], key: str) -> float | None:
    """The mean of metric ``key`` of a method's summary entry, or ``None``."""
    s = m.get("metrics", {}).get(key)
    return None if s is None else s.get("mean")


def pct(x: float | None) -> str:
    """A share as ``12.3 %``, ``–`` for ``None``."""
    return "–" if x is None else f"{100 * x:.1f} %"


def num3(x: float | None) -> str:
    """``x`` with 3 decimals, ``–`` for ``None``."""
    return "–" if x is None else f"{x:.3f}"


__all__ = [
    "Comparison",
    "compare",
    "fmt_rate",
    "fmt_signed",
    "fmt_stat",
    "md_table",
    "mean_ci",
    "mean_of",
    "missing_note",
    "num",
    "num3",
    "pct",
    "pct_change",
    "stat_mean",
    "wilson",
]
