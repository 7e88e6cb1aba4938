"""Figures of a benchmark report, drawn from the logs kept in the store (paper Figs. 12–22).

Each figure function takes the open :class:`~hinav.bench.store.Store` and the output
directory and returns a :class:`Figure` whose ``path`` is ``None`` (with a ``note``
saying why) when the data it needs is not in the store: a suite that was not run, a
method whose trials all errored, logs not kept (``--keep-logs 0``), a log column a
component does not write (``np``) or a timing it does not measure (``solve_ms``).

The worlds are rebuilt from the scenario spec stored with each log, so no generator code
runs here. Matplotlib (Agg) is imported only inside the drawing functions.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from hinav.bench.store import Store, StoredLog

PLANNING = "paper-planning"
TRACKING = "paper-tracking"
SCENE1 = "scene-1"
SCENE2 = "scene-2"
PLANNING_METHODS = ("dwa+adaptive-mpc", "improved-dwa+adaptive-mpc")
TRACKING_METHODS = ("improved-dwa+pid", "improved-dwa+mpc", "improved-dwa+adaptive-mpc")
SCENE2_METHODS = ("dwa+pid", "improved-dwa+adaptive-mpc")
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


def _common_logs(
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


def _world(log: StoredLog) -> Any:
    from hinav.config import validate
    from hinav.scenario.spec import ScenarioSpec, build_scenario

    spec = validate(ScenarioSpec, log.scenario, source="stored scenario")
    return build_scenario(spec)


def _missing_note(missing: Sequence[str]) -> str:
    return f" No log for {', '.join(missing)}." if missing else ""


def _paths(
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
    trial, logs, missing = _common_logs(store, suite, methods)
    if trial is None or not logs:
        return Figure(
            key, title, suite, None, f"skipped: no kept log of {suite} ({', '.join(methods)})."
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from hinav.viz.plots import draw_world

    first = next(iter(logs.values()))
    scn = _world(first)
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
    path = _save(fig, out / f"{key}.png")
    return Figure(key, title, suite, path, f"Trial {trial}.{_missing_note(missing)}")


def _save(fig: Any, path: FsPath) -> FsPath:
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def _series(
    store: Store,
    out: FsPath,
    *,
    key: str,
    title: str,
    suite: str,
    methods: Sequence[str],
    columns: Sequence[tuple[str, str]],
) -> Figure:
    trial, logs, missing = _common_logs(store, suite, methods)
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
    path = _save(fig, out / f"{key}.png")
    return Figure(key, title, suite, path, f"Trial {trial}.{_missing_note(missing)}")


def fig12_planning(store: Store, out: FsPath) -> Figure:
    """Fig. 12: driven paths (and local paths) of the standard and the improved DWA."""
    return _paths(
        store,
        out,
        key="fig12_planning_paths",
        title="Fig. 12 analogue: standard vs improved DWA (+ adaptive MPC)",
        suite=PLANNING,
        methods=PLANNING_METHODS,
        local_paths=True,
    )


def fig13_tracking(store: Store, out: FsPath) -> Figure:
    """Fig. 13: driven paths of the three trackers behind the improved DWA."""
    return _paths(
        store,
        out,
        key="fig13_tracking_paths",
        title="Fig. 13 analogue: PID vs MPC (Np=10) vs adaptive MPC",
        suite=TRACKING,
        methods=TRACKING_METHODS,
    )


def fig14_tracking_error(store: Store, out: FsPath) -> Figure:
    """Fig. 14: tracking error in x and y over time (against the tracked reference)."""
    return _series(
        store,
        out,
        key="fig14_tracking_error",
        title="Fig. 14 analogue: tracking error",
        suite=TRACKING,
        methods=TRACKING_METHODS,
        columns=(("err_x", "error x [m]"), ("err_y", "error y [m]")),
    )


def fig15_horizon_solve(store: Store, out: FsPath) -> Figure:
    """Fig. 15: (a) prediction horizon over time, (b) distribution of the MPC solve time."""
    key, title = "fig15_horizon_solve_time", "Fig. 15 analogue: horizon and solve time"
    methods = TRACKING_METHODS[1:]
    trial, logs, missing = _common_logs(store, TRACKING, methods)
    with_np = {m: lg for m, lg in logs.items() if "np" in lg.columns}
    with_solve = {m: lg for m, lg in logs.items() if "solve_ms" in lg.timing}
    if not with_np and not with_solve:
        return Figure(
            key,
            title,
            TRACKING,
            None,
            "skipped: no kept MPC log with an `np` column or a `solve_ms` timing.",
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 3.8), dpi=110)
    for i, m in enumerate(methods):
        if m in with_np:
            lg = with_np[m]
            ax_a.step(
                lg.columns["t"],
                lg.columns["np"],
                where="post",
                lw=0.9,
                color=COLORS[i + 1],
                label=m,
            )
    ax_a.set_xlabel("t [s]")
    ax_a.set_ylabel("prediction horizon Np [-]")
    ax_a.set_title("(a) prediction horizon", fontsize=9)
    ax_a.grid(alpha=0.3)
    if with_np:
        ax_a.legend(fontsize=7)
    data, labels = [], []
    for m in methods:
        if m in with_solve:
            v = with_solve[m].timing["solve_ms"]
            data.append(v[np.isfinite(v)])
            labels.append(m)
    if data:
        ax_b.boxplot(data, showmeans=True)
        ax_b.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
    ax_b.set_ylabel("solve time [ms]")
    ax_b.set_title("(b) MPC solve time per cycle", fontsize=9)
    ax_b.grid(alpha=0.3)
    fig.suptitle(f"{title} ({TRACKING}, trial {trial})", fontsize=9)
    fig.tight_layout()
    path = _save(fig, out / f"{key}.png")
    notes = _missing_note(missing)
    if not with_np:
        notes += " No `np` column: panel (a) empty."
    if not with_solve:
        notes += " No `solve_ms` timing: panel (b) empty."
    return Figure(key, title, TRACKING, path, f"Trial {trial}.{notes}")


def fig19_scene1(store: Store, out: FsPath) -> Figure:
    """Fig. 19: scene I, passing between two obstacles and bypassing the third."""
    return _paths(
        store,
        out,
        key="fig19_scene1",
        title="Fig. 19 analogue: scene I",
        suite=SCENE1,
        methods=PLANNING_METHODS,
        local_paths=True,
    )


def fig21_scene2(store: Store, out: FsPath) -> Figure:
    """Fig. 21: scene II, the robot and the walking person at six instants."""
    return _paths(
        store,
        out,
        key="fig21_scene2",
        title="Fig. 21 analogue: scene II",
        suite=SCENE2,
        methods=SCENE2_METHODS,
        moving_snapshots=True,
    )


def fig22_scene2_error(store: Store, out: FsPath) -> Figure:
    """Fig. 22: scene II tracking error in x and y over time."""
    return _series(
        store,
        out,
        key="fig22_scene2_error",
        title="Fig. 22 analogue: scene II tracking error",
        suite=SCENE2,
        methods=SCENE2_METHODS,
        columns=(("err_x", "error x [m]"), ("err_y", "error y [m]")),
    )


FIGURES: tuple[tuple[str, Callable[[Store, FsPath], Figure]], ...] = (
    (PLANNING, fig12_planning),
    (TRACKING, fig13_tracking),
    (TRACKING, fig14_tracking_error),
    (TRACKING, fig15_horizon_solve),
    (SCENE1, fig19_scene1),
    (SCENE2, fig21_scene2),
    (SCENE2, fig22_scene2_error),
)
"""(suite, figure function) of every report figure, in the paper's order."""


def suite_paths(store: Store, out: FsPath, suite: str, methods: Sequence[str]) -> Figure:
    """The driven paths of every method of any suite (for suites without a paper figure)."""
    return _paths(
        store,
        out,
        key=f"paths_{suite}",
        title=f"{suite}: driven paths",
        suite=suite,
        methods=methods,
    )


__all__ = [
    "FIGURES",
    "Figure",
    "fig12_planning",
    "fig13_tracking",
    "fig14_tracking_error",
    "fig15_horizon_solve",
    "fig19_scene1",
    "fig21_scene2",
    "fig22_scene2_error",
    "suite_paths",
]
