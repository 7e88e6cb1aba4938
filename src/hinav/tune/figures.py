"""The figures of a study's report: optimisation history, parameter importances and the
Pareto front (matplotlib, Agg; imported inside the drawing functions).

Each function takes plain data (the report's own records of the trials), draws one PNG
and returns its path.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from hinav.tune.objectives import Objective


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def history_figure(
    path: FsPath, objectives: Sequence[Objective], trials: Sequence[Mapping[str, Any]]
) -> FsPath:
    """Each objective's value per trial (one panel each), the best so far as a step line,
    the defaults' trial circled and failed trials as red crosses on the axis.

    Args:
        path: The PNG to write.
        objectives: The study's objectives.
        trials: ``{"number", "state", "values", "defaults"}`` per trial.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(
        len(objectives), 1, figsize=(7.0, 2.6 * len(objectives)), squeeze=False, sharex=True
    )
    done = [t for t in trials if t["state"] == "COMPLETE"]
    failed = [t["number"] for t in trials if t["state"] == "FAIL"]
    for i, (ax, obj) in enumerate(zip(axes[:, 0], objectives, strict=True)):
        x = np.array([t["number"] for t in done], dtype=float)
        y = np.array([t["values"][i] for t in done], dtype=float)
        ax.plot(x, y, "o", ms=4, color="tab:blue", label="trial")
        if len(y):
            best = np.minimum.accumulate(y) if obj.direction == "minimize" else None
            if best is None:
                best = np.maximum.accumulate(y)
            ax.step(x, best, where="post", color="tab:orange", label="best so far")
        for t in done:
            if t.get("defaults"):
                ax.plot(t["number"], t["values"][i], "o", ms=10, mfc="none", color="k",
                        label="defaults")  # fmt: skip
        if failed:
            lo = ax.get_ylim()[0]
            ax.plot(failed, [lo] * len(failed), "x", color="tab:red", label="failed")
        ax.set_ylabel(obj.label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("trial")
    fig.suptitle("optimisation history")
    return _save(plt, fig, path)


def importance_figure(
    path: FsPath, objectives: Sequence[Objective], importances: Mapping[str, Mapping[str, float]]
) -> FsPath:
    """Each parameter's importance for each objective (horizontal bars).

    Args:
        path: The PNG to write.
        objectives: The study's objectives.
        importances: Objective name -> parameter name -> importance (summing to 1).
    """
    plt = _pyplot()
    names = sorted({p for imp in importances.values() for p in imp})
    fig, ax = plt.subplots(figsize=(7.0, 0.5 + 0.45 * max(len(names), 1) * len(objectives)))
    height = 0.8 / max(len(objectives), 1)
    ys = np.arange(len(names), dtype=float)
    for j, obj in enumerate(objectives):
        imp = importances.get(obj.name, {})
        ax.barh(ys + j * height, [imp.get(n, 0.0) for n in names], height, label=obj.label)
    ax.set_yticks(ys + height * (len(objectives) - 1) / 2, names, fontsize=7)
    ax.set_xlabel("importance (PED-ANOVA) [-]")
    ax.invert_yaxis()
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    return _save(plt, fig, path)


def pareto_figure(
    path: FsPath,
    objectives: Sequence[Objective],
    trials: Sequence[Mapping[str, Any]],
    front: Sequence[int],
    chosen: int | None,
) -> FsPath:
    """The first two objectives of every completed trial, the Pareto front joined, the
    recommended trial starred and the defaults circled.

    Args:
        path: The PNG to write.
        objectives: The study's objectives (at least two).
        trials: ``{"number", "state", "values", "defaults"}`` per trial.
        front: Trial numbers on the Pareto front.
        chosen: The recommended trial's number.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    done = [t for t in trials if t["state"] == "COMPLETE"]
    xy = np.array([t["values"][:2] for t in done], dtype=float).reshape(-1, 2)
    ax.plot(xy[:, 0], xy[:, 1], "o", ms=4, color="tab:blue", alpha=0.6, label="trial")
    on_front = sorted((t for t in done if t["number"] in set(front)), key=lambda t: t["values"][0])
    if on_front:
        f = np.array([t["values"][:2] for t in on_front], dtype=float)
        ax.plot(f[:, 0], f[:, 1], "o-", ms=6, color="tab:orange", label="Pareto front")
    for t in done:
        if t["number"] == chosen:
            ax.plot(*t["values"][:2], "*", ms=16, color="tab:red", label="recommended")
        if t.get("defaults"):
            ax.plot(*t["values"][:2], "o", ms=11, mfc="none", color="k", label="defaults")
    ax.set_xlabel(objectives[0].label + f" ({objectives[0].direction})")
    ax.set_ylabel(objectives[1].label + f" ({objectives[1].direction})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(plt, fig, path)


def _save(plt: Any, fig: Any, path: FsPath) -> FsPath:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["history_figure", "importance_figure", "pareto_figure"]
