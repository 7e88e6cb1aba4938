"""Figures: the world, the global path, the driven path, local paths and sub-goals (and
the people's paths, from the log's ``person<i>_x``, ``person<i>_y``).

Matplotlib is imported here only; nothing below ``hinav.viz`` draws.
"""

from __future__ import annotations

from pathlib import Path as FsPath
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle, Polygon

from hinav.core.path import Path
from hinav.core.world import World
from hinav.sim.crowd import logged_positions


def draw_world(ax: Axes, world: World, *, t_max: float = 0.0, show_tracks: bool = True) -> None:
    """Draw the map, static obstacles and moving obstacles' tracks on ``ax``."""
    if world.grid is not None:
        g = world.grid
        x0, y0, x1, y1 = g.extent
        img = np.where(g.occupied, 0.15, np.where(g.unknown, 0.7, 1.0))
        ax.imshow(
            img,
            origin="lower",
            extent=(x0, x1, y0, y1),
            cmap="gray",
            vmin=0,
            vmax=1,
            interpolation="nearest",
            zorder=0,
        )
    for c in world.circles:
        ax.add_patch(Circle((c.center[0], c.center[1]), c.radius, color="0.35", zorder=2))
    for p in world.polygons:
        ax.add_patch(Polygon(p.points, closed=True, color="0.45", zorder=2))
    for m in world.moving:
        if show_tracks and len(m.waypoints) > 1:
            ax.plot(m.waypoints[:, 0], m.waypoints[:, 1], ":", color="tab:orange", lw=1, zorder=3)
        times = np.linspace(0.0, max(t_max, 1e-9), 6) if t_max > 0 else np.array([0.0])
        for k, t in enumerate(times):
            alpha = 0.15 + 0.6 * k / max(len(times) - 1, 1)
            pos = m.position_at(t)
            if m.radius is not None:
                ax.add_patch(
                    Circle((pos[0], pos[1]), m.radius, color="tab:orange", alpha=alpha, zorder=3)
                )
            elif m.polygon is not None:
                ax.add_patch(Polygon(m.polygon + pos, color="tab:orange", alpha=alpha, zorder=3))
    x0, y0, x1, y1 = world.bounds
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.6", lw=0.8, zorder=1)


def plot_trajectory(
    out: str | FsPath,
    world: World,
    global_path: Path,
    log_columns: dict[str, np.ndarray],
    *,
    start: np.ndarray,
    goal: np.ndarray,
    final_pose: np.ndarray | None = None,
    local_paths: list[tuple[float, np.ndarray]] | None = None,
    subgoals: list[np.ndarray] | None = None,
    title: str = "",
) -> FsPath:
    """Write ``trajectory.png``: world, global path, driven path (by mode), local paths."""
    fig, ax = plt.subplots(figsize=(9, 6), dpi=110)
    t = log_columns.get("t")
    t_max = float(t[-1]) if t is not None and len(t) else 0.0
    draw_world(ax, world, t_max=t_max)
    ax.plot(
        global_path.points[:, 0],
        global_path.points[:, 1],
        "--",
        color="tab:blue",
        lw=1.2,
        label="global path",
        zorder=4,
    )
    for i, (_, pts) in enumerate(local_paths or []):
        ax.plot(
            pts[:, 0],
            pts[:, 1],
            "-",
            color="tab:green",
            lw=0.8,
            alpha=0.6,
            zorder=5,
            label="local paths" if i == 0 else None,
        )
    if subgoals:
        sg = np.array(subgoals)
        ax.plot(sg[:, 0], sg[:, 1], "*", color="tab:purple", ms=8, zorder=7, label="sub-goals")
    x, y = log_columns.get("x"), log_columns.get("y")
    if x is not None and y is not None and len(x):
        xs, ys = np.asarray(x), np.asarray(y)
        if final_pose is not None:
            xs, ys = np.append(xs, final_pose[0]), np.append(ys, final_pose[1])
        ax.plot(xs, ys, "-", color="tab:red", lw=1.6, label="driven path", zorder=6)
        mode = log_columns.get("mode")
        if mode is not None and np.any(mode > 0.5):
            m = np.asarray(mode) > 0.5
            ax.plot(
                np.asarray(x)[m],
                np.asarray(y)[m],
                ".",
                color="tab:red",
                ms=2.5,
                alpha=0.6,
                zorder=6,
                label="avoidance mode",
            )
    people = logged_positions(log_columns)
    if people is not None and len(people):
        for k in range(people.shape[1]):
            ax.plot(
                people[:, k, 0], people[:, k, 1], ":", color="tab:pink", lw=1.2, zorder=5,
                label="people" if k == 0 else None,
            )  # fmt: skip
        ax.plot(people[-1, :, 0], people[-1, :, 1], "o", color="tab:pink", ms=5, zorder=6)
    ax.plot(start[0], start[1], "o", color="black", ms=6, zorder=8, label="start")
    ax.plot(goal[0], goal[1], "X", color="black", ms=8, zorder=8, label="goal")
    ax.set_aspect("equal")
    x0, y0, x1, y1 = world.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize=7, framealpha=0.8)
    fig.tight_layout()
    path = FsPath(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def save_figure(fig: Any, out: str | FsPath) -> FsPath:
    path = FsPath(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
