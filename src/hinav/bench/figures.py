"""Drawing report figures from the logs kept in the store (each suite owns its figures).

The suites of :mod:`hinav.bench.suites` build their figures (the analogues of the paper's
Figs. 12–22) from :func:`paths_figure` and :func:`series_figure`; a suite without figures
of its own gets :func:`suite_paths`. Each figure function takes the open
:class:`~hinav.bench.store.Store` and the output directory and returns a :class:`Figure`
whose ``path`` is ``None`` (with a ``note`` saying why) when the data it needs is not in
the store: a suite that was not run, a method whose trials all errored, logs not kept
(``--keep-logs 0``), a log column a component does not write (``np``) or a timing it does
not measure (``solve_ms``).

The worlds are rebuilt from the scenario spec stored with each log, so no generator code
runs here. Matplotlib (Agg) is imported only inside the drawing functions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from hinav.bench.store import Store, StoredLog

COLORS = ("tab:red", "tab:green", "tab:blue", "tab:purple", "tab:orange", "tab:brown")


@dataclass
class Figure:
    """One report figure.

    Attributes:
        key: Short id (``"fig12"``).
        title: Caption (which paper figure it is the analogue of).
        suite: The suite it is drawn from.
        path: The PNG written, or ``None`` when skipped.
        note: Why it was skipped or what it shows (trial, methods missing).
    """

    key: str
    title: str
    suite: str
    path: FsPath | None
    note: str = ""


def common_logs(
    store: Store, suite: str, methods: Sequence[str]
) -> tuple[int | None, dict[str, StoredLog], list[str]]:
    """Logs of the lowest trial that has the most of ``methods`` (the same world for all)."""
    keys = store.log_keys(suite)
    by_trial: dict[int, list[str]] = {}
    for m, t in keys:
        if m in methods:
            by_trial.setdefault(t, []).append(m)
    if not by_trial:
        return None, {}, list(methods)
    best = max(sorted(by_trial), key=lambda t: len(by_trial[t]))
    logs = {}
    for m in methods:
        if m in by_trial[best]:
            log = store.log(suite, m, best)
            if log is not None:
                logs[m] = log
    missing = [m for m in methods if m not in logs]
    return best, logs, missing


def stored_world(log: StoredLog) -> Any:
    from hinav.config import validate
    from hinav.scenario.spec import ScenarioSpec, build_scenario

    spec = validate(ScenarioSpec, log.scenario, source="stored scenario")
    return build_scenario(spec)


def missing_logs_note(missing: Sequence[str]) -> str:
    return f" No log for {', '.join(missing)}." if missing else ""


def paths_figure(
    store: Store,
    out: FsPath,
    *,
    key: str,
    title: str,
    suite: str,
    methods: Sequence[str],
    local_paths: bool = False,
    moving_snapshots: bool = False,
) -> Figure:
    trial, logs, missing = common_logs(store, suite, methods)
    if trial is None or not logs:
        return Figure(
            key, title, suite, None, f"skipped: no kept log of {suite} ({', '.join(methods)})."
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from hinav.sim.crowd import logged_positions
    from hinav.viz.plots import draw_world

    first = next(iter(logs.values()))
    scn = stored_world(first)
    t_max = max(float(lg.columns["t"][-1]) if len(lg.columns["t"]) else 0.0 for lg in logs.values())
    x0, y0, x1, y1 = scn.world.bounds
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    fig, ax = plt.subplots(figsize=(9, float(np.clip(9 * aspect, 3.5, 11))), dpi=110)
    draw_world(ax, scn.world, t_max=0.0 if moving_snapshots else t_max, show_tracks=True)
    gp = first.global_path
    ax.plot(gp[:, 0], gp[:, 1], "--", color="0.2", lw=1.0, label="global path", zorder=4)
    for i, (m, lg) in enumerate(logs.items()):
        color = COLORS[i % len(COLORS)]
        x = np.append(lg.columns["x"], lg.final_pose[0])
        y = np.append(lg.columns["y"], lg.final_pose[1])
        status = lg.meta.get("status", "?")
        ax.plot(x, y, "-", color=color, lw=1.4, label=f"{m} ({status})", zorder=6)
        if local_paths:
            for j, (_, pts) in enumerate(lg.local_paths):
                ax.plot(
                    pts[:, 0],
                    pts[:, 1],
                    "-",
                    color=color,
                    lw=0.5,
                    alpha=0.35,
                    zorder=5,
                    label=f"{m}: local paths" if j == 0 else None,
                )
        people = logged_positions(lg.columns)
        if people is not None and i == 0:  # they react to each robot: the first method's
            for k in range(people.shape[1]):
                ax.plot(
                    people[:, k, 0], people[:, k, 1], ":", color="tab:pink", lw=1.0, zorder=5,
                    label=f"people ({m})" if k == 0 else None,
                )  # fmt: skip
        if moving_snapshots and scn.world.moving and len(lg.columns["t"]):
            t = lg.columns["t"]
            for k, tk in enumerate(np.linspace(0.0, float(t[-1]), 6)):
                idx = int(np.searchsorted(t, tk).clip(0, len(t) - 1))
                ax.plot(
                    lg.columns["x"][idx], lg.columns["y"][idx], "o", color=color, ms=4, zorder=7
                )
                if i == 0:
                    for mv in scn.world.moving:
                        pos = mv.position_at(float(t[idx]))
                        if mv.radius is not None:
                            ax.add_patch(
                                Circle(
                                    pos,
                                    mv.radius,
                                    color="tab:orange",
                                    alpha=0.2 + 0.12 * k,
                                    zorder=3,
                                )
                            )
                        ax.annotate(f"{t[idx]:.0f}s", pos, fontsize=6, zorder=8)
    ax.plot(*scn.start[:2], "o", color="black", ms=6, zorder=8, label="start")
    ax.plot(*scn.goal[:2], "X", color="black", ms=8, zorder=8, label="goal")
    ax.set_aspect("equal")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{title} ({suite}, trial {trial})", fontsize=9)
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    path = save(fig, out / f"{key}.png")
    return Figure(key, title, suite, path, f"Trial {trial}.{missing_logs_note(missing)}")


def save(fig: Any, path: FsPath) -> FsPath:
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def series_figure(
    store: Store,
    out: FsPath,
    *,
    key: str,
    title: str,
    suite: str,
    methods: Sequence[str],
    columns: Sequence[tuple[str, str]],
) -> Figure:
    trial, logs, missing = common_logs(store, suite, methods)
    if trial is None or not logs:
        return Figure(
            key, title, suite, None, f"skipped: no kept log of {suite} ({', '.join(methods)})."
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        len(columns), 1, figsize=(9, 2.6 * len(columns)), dpi=110, sharex=True, squeeze=False
    )
    for ax, (col, label) in zip(axes[:, 0], columns, strict=True):
        for i, (m, lg) in enumerate(logs.items()):
            if col in lg.columns:
                ax.plot(
                    lg.columns["t"],
                    lg.columns[col],
                    "-",
                    lw=0.9,
                    color=COLORS[i % len(COLORS)],
                    label=m,
                )
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=7)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(f"{title} ({suite}, trial {trial})", fontsize=9)
    fig.tight_layout()
    path = save(fig, out / f"{key}.png")
    return Figure(key, title, suite, path, f"Trial {trial}.{missing_logs_note(missing)}")


def suite_paths(store: Store, out: FsPath, suite: str, methods: Sequence[str]) -> Figure:
    """The driven paths of every method of any suite (for suites without a paper figure)."""
    return paths_figure(
        store,
        out,
        key=f"paths_{suite}",
        title=f"{suite}: driven paths",
        suite=suite,
        methods=methods,
    )


__all__ = [
    "COLORS",
    "Figure",
    "common_logs",
    "missing_logs_note",
    "paths_figure",
    "save",
    "series_figure",
    "stored_world",
    "suite_paths",
]
