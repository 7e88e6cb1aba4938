"""Episode animations: ``episode.mp4`` (imageio + imageio-ffmpeg) or ``episode.gif``.

Each frame shows the world with the moving obstacles and the people (``world.people``,
from the log's ``person<i>_x``, ``person<i>_y``) where they are at that instant, the
robot's footprint and heading, the lidar returns, the global path, the local path in use,
the sub-goal candidates of the last replan and the chosen one, the MPC's predicted poses,
and the time, the mode and the prediction horizon (Np) as text.

Frames are rendered every k-th control cycle so that the video shows ``fps`` frames per
second of simulation time and plays in real time. The figure is built once and only the
moving artists are updated per frame. The MP4 goes through imageio's ffmpeg plugin
(imageio-ffmpeg ships its own ffmpeg binary); without it the animation is a GIF written
by Pillow (a matplotlib dependency).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon

from hinav._types import FloatArray
from hinav.core.lidar import Scan
from hinav.core.path import Path
from hinav.scenario.spec import Scenario
from hinav.sim.crowd import logged_positions

_PX = 16  # frame sizes are multiples of this [px] (H.264 macro blocks)


@dataclass
class FrameState:
    """What one frame shows.

    Attributes:
        t: Simulation time [s].
        pose: ``(3,)`` robot pose (x [m], y [m], yaw [rad]).
        scan: The lidar scan, or ``None``.
        trail: ``(K, 2)`` driven path so far [m], or ``None``.
        local_path: ``(M, 2)`` local path in use [m], or ``None``.
        candidates: ``(C, 2)`` sub-goal candidates of the last replan [m], or ``None``.
        subgoal: ``(2,)`` chosen sub-goal [m], or ``None``.
        prediction: ``(N, 3)`` MPC predicted poses, or ``None``.
        mode: Planner mode (``nominal`` / ``avoidance``), or ``""``.
        horizon: The MPC's prediction horizon Np [-], or ``None``.
        people: ``(N, 2)`` the people's centres [m] (``world.people``), or ``None``.
    """

    t: float
    pose: FloatArray
    scan: Scan | None = None
    trail: FloatArray | None = None
    local_path: FloatArray | None = None
    candidates: FloatArray | None = None
    subgoal: FloatArray | None = None
    prediction: FloatArray | None = None
    mode: str = ""
    horizon: int | None = None
    people: FloatArray | None = None


def _empty() -> FloatArray:
    return np.zeros((0, 2))


def _outline(scenario: Scenario) -> FloatArray:
    fp = scenario.robot.footprint
    if fp.radius is not None:
        a = np.linspace(0.0, 2.0 * math.pi, 25)[:-1]
        return np.asarray(fp.radius * np.stack([np.cos(a), np.sin(a)], axis=-1))
    return np.asarray(fp.polygon, dtype=float)


class Renderer:
    """Draws :class:`FrameState` s of one scenario into RGB arrays.

    Args:
        scenario: The world, the robot and the goal.
        global_path: Drawn as a dashed line, or ``None``.
        size: Figure width and height [in] (the height follows the world's aspect if
            ``None``).
        dpi: Resolution [px/in].
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        global_path: Path | None = None,
        size: tuple[float, float] | None = None,
        dpi: int = 80,
    ) -> None:
        self.scenario = scenario
        world = scenario.world
        x0, y0, x1, y1 = world.bounds
        if size is None:
            width = 10.0
            height = min(8.0, max(3.0, width * (y1 - y0) / max(x1 - x0, 1e-9) + 0.6))
            size = (width, height)
        w_px = max(_PX, round(size[0] * dpi / _PX) * _PX)
        h_px = max(_PX, round(size[1] * dpi / _PX) * _PX)
        self.fig = plt.figure(figsize=(w_px / dpi, h_px / dpi), dpi=dpi)
        ax = self.fig.add_axes((0.05, 0.08, 0.93, 0.84))
        self.ax = ax
        if world.grid is not None:
            g = world.grid
            gx0, gy0, gx1, gy1 = g.extent
            img = np.where(g.occupied, 0.15, np.where(g.unknown, 0.7, 1.0))
            ax.imshow(
                img,
                origin="lower",
                extent=(gx0, gx1, gy0, gy1),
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
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.6", lw=0.8, zorder=1)
        self.movers: list[tuple[Any, Any]] = []
        for m in world.moving:
            if m.radius is not None:
                patch: Any = Circle((0.0, 0.0), m.radius, color="tab:orange", alpha=0.85, zorder=3)
            else:
                patch = Polygon(np.asarray(m.polygon), closed=True, color="tab:orange", zorder=3)
            ax.add_patch(patch)
            self.movers.append((m, patch))
        self.people: list[Circle] = []
        for person in scenario.spec.world.people:
            disc = Circle((0.0, 0.0), person.radius, color="tab:pink", alpha=0.9, zorder=3)
            disc.set_visible(False)
            ax.add_patch(disc)
            self.people.append(disc)
        if global_path is not None:
            gp = global_path.points
            ax.plot(
                gp[:, 0], gp[:, 1], "--", color="tab:blue", lw=1.0, zorder=4, label="global path"
            )
        goal = scenario.goal
        ax.plot(goal[0], goal[1], "X", color="black", ms=8, zorder=8, label="goal")
        (self.trail,) = ax.plot([], [], "-", color="tab:red", lw=1.2, alpha=0.7, zorder=5)
        (self.local,) = ax.plot(
            [], [], "-", color="tab:green", lw=1.6, zorder=6, label="local path"
        )
        (self.pred,) = ax.plot(
            [], [], ".-", color="tab:purple", lw=1.2, ms=3, zorder=7, label="MPC prediction"
        )
        self.scan = ax.scatter([], [], s=2, color="tab:red", zorder=6, label="scan")
        self.cands = ax.scatter(
            [],
            [],
            s=14,
            marker="o",
            facecolors="none",
            edgecolors="tab:purple",
            zorder=7,
            label="sub-goal candidates",
        )
        (self.chosen,) = ax.plot(
            [], [], "*", color="magenta", ms=12, zorder=8, label="chosen sub-goal"
        )
        self.outline = _outline(scenario)
        self.robot = Polygon(
            self.outline, closed=True, fc="tab:blue", ec="navy", alpha=0.8, zorder=9
        )
        ax.add_patch(self.robot)
        (self.heading,) = ax.plot([], [], "-", color="white", lw=1.5, zorder=10)
        self.text = ax.text(
            0.01,
            0.98,
            "",
            transform=ax.transAxes,
            va="top",
            ha="left",
            fontsize=9,
            family="monospace",
            zorder=11,
            bbox={"fc": "white", "alpha": 0.8, "lw": 0},
        )
        ax.set_aspect("equal")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.tick_params(labelsize=7)
        ax.legend(loc="lower right", fontsize=6, framealpha=0.8, ncol=2)
        self.reach = float(np.max(np.linalg.norm(self.outline, axis=1)))

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)`` of the frames [px]."""
        w, h = self.fig.canvas.get_width_height()
        return (h, w)

    def draw(self, state: FrameState) -> np.ndarray:
        """The frame for ``state`` as an ``(H, W, 3)`` uint8 array."""
        x, y, yaw = (float(v) for v in state.pose[:3])
        c, s = math.cos(yaw), math.sin(yaw)
        body = self.outline @ np.array([[c, s], [-s, c]]) + (x, y)
        self.robot.set_xy(body)
        self.heading.set_data([x, x + self.reach * c], [y, y + self.reach * s])
        for m, patch in self.movers:
            pos = m.position_at(state.t)
            if isinstance(patch, Circle):
                patch.center = (float(pos[0]), float(pos[1]))
            else:
                patch.set_xy(np.asarray(m.polygon) + pos)
        for k, disc in enumerate(self.people):
            shown = state.people is not None and k < len(state.people)
            disc.set_visible(shown)
            if shown:
                assert state.people is not None
                disc.center = (float(state.people[k, 0]), float(state.people[k, 1]))
        self.scan.set_offsets(state.scan.points() if state.scan is not None else _empty())
        trail = state.trail if state.trail is not None else _empty()
        self.trail.set_data(trail[:, 0], trail[:, 1])
        lp = state.local_path if state.local_path is not None else _empty()
        self.local.set_data(lp[:, 0], lp[:, 1])
        pred = state.prediction if state.prediction is not None else _empty()
        self.pred.set_data(pred[:, 0], pred[:, 1])
        cands = state.candidates if state.candidates is not None else _empty()
        self.cands.set_offsets(cands[:, :2])
        sg = state.subgoal
        self.chosen.set_data([] if sg is None else [sg[0]], [] if sg is None else [sg[1]])
        lines = [f"t = {state.t:6.1f} s"]
        if state.mode:
            lines.append(f"mode: {state.mode}")
        if state.horizon is not None:
            lines.append(f"Np = {state.horizon}")
        self.text.set_text("\n".join(lines))
        self.fig.canvas.draw()
        rgba = np.asarray(self.fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
        return np.ascontiguousarray(rgba[..., :3])

    def close(self) -> None:
        plt.close(self.fig)


def render_frame(scenario: Scenario, state: FrameState, **kwargs: Any) -> np.ndarray:
    """One frame as an ``(H, W, 3)`` uint8 array (builds and closes a :class:`Renderer`)."""
    renderer = Renderer(scenario, **kwargs)
    try:
        return renderer.draw(state)
    finally:
        renderer.close()


def frame_states(
    columns: dict[str, FloatArray],
    trace: Sequence[dict[str, Any]],
    scans: Sequence[Scan] | None,
    local_paths: Sequence[tuple[float, FloatArray]],
    rows: Sequence[int],
) -> list[FrameState]:
    """The :class:`FrameState` of each log row in ``rows`` (trace entries match rows)."""
    t = np.asarray(columns["t"], dtype=float)
    xy = np.stack([columns["x"], columns["y"]], axis=-1)
    poses = np.stack([columns["x"], columns["y"], columns["yaw"]], axis=-1)
    people = logged_positions(columns)
    wanted = set(rows)
    out: list[FrameState] = []
    candidates: FloatArray | None = None
    lp_index = -1
    for i in range(len(t)):
        entry = trace[i] if i < len(trace) else {}
        replan = entry.get("replan")
        if isinstance(replan, dict) and replan.get("candidates"):
            candidates = np.asarray(replan["candidates"], dtype=float).reshape(-1, 2)
        while lp_index + 1 < len(local_paths) and local_paths[lp_index + 1][0] <= t[i] + 1e-9:
            lp_index += 1
        if i not in wanted:
            continue
        mode = str(entry.get("mode", ""))
        avoiding = mode == "avoidance"
        sg = entry.get("subgoal")
        pred = entry.get("prediction")
        tracker = entry.get("tracker") or {}
        np_value = tracker.get("np") if isinstance(tracker, dict) else None
        out.append(
            FrameState(
                t=float(t[i]),
                pose=poses[i],
                scan=scans[i] if scans is not None else None,
                trail=xy[: i + 1],
                local_path=local_paths[lp_index][1] if avoiding and lp_index >= 0 else None,
                candidates=candidates if avoiding else None,
                subgoal=np.asarray(sg, dtype=float) if sg is not None and avoiding else None,
                prediction=np.asarray(pred, dtype=float).reshape(-1, 3) if pred else None,
                mode=mode,
                horizon=int(np_value) if isinstance(np_value, int | float) else None,
                people=people[i] if people is not None else None,
            )
        )
    return out


def frame_rows(times: FloatArray, period: float, fps: float) -> list[int]:
    """Rows to render: every k-th cycle, k = max(1, round(1 / (fps * period))), and the last."""
    if fps <= 0:
        raise ValueError("fps must be > 0")
    n = len(times)
    k = max(1, round(1.0 / (fps * period)))
    rows = list(range(0, n, k))
    if n and rows[-1] != n - 1:
        rows.append(n - 1)
    return rows


def animate_episode(
    out_dir: str | FsPath,
    scenario: Scenario,
    columns: dict[str, FloatArray],
    *,
    trace: Sequence[dict[str, Any]],
    global_path: Path,
    local_paths: Sequence[tuple[float, FloatArray]] = (),
    scans: Sequence[Scan] | None = None,
    fps: float = 5.0,
    fmt: str = "auto",
    progress: Any = None,
) -> FsPath:
    """Write ``out_dir/episode.mp4`` (or ``episode.gif``) of an episode.

    Args:
        out_dir: Output directory.
        scenario: The scenario.
        columns: The log's columns.
        trace: The per-cycle decision trace (one entry per log row).
        global_path: The global path.
        local_paths: ``(time [s], (M, 2) points [m])`` of each new local path.
        scans: One scan per log row, or ``None``.
        fps: Frames per second of simulation time (and of playback) [1/s].
        fmt: ``"mp4"``, ``"gif"`` or ``"auto"`` (MP4 when imageio-ffmpeg is there).
        progress: A ``rich.console.Console`` for a progress bar, or ``None``.

    Returns:
        The file written.
    """
    import imageio.v2 as imageio

    period = float(scenario.spec.sim.control_period)
    rows = frame_rows(np.asarray(columns["t"]), period, fps)
    states = frame_states(columns, trace, scans, local_paths, rows)
    if fmt == "auto":
        fmt = "mp4" if _have_ffmpeg() else "gif"
    if fmt not in ("mp4", "gif"):
        raise ValueError("fmt must be mp4, gif or auto")
    out = FsPath(out_dir) / f"episode.{fmt}"
    out.parent.mkdir(parents=True, exist_ok=True)
    renderer = Renderer(scenario, global_path=global_path)
    if fmt == "mp4":
        writer = imageio.get_writer(
            out,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            quality=6,
            macro_block_size=_PX,
            ffmpeg_log_level="error",
        )
    else:
        writer = imageio.get_writer(out, format="GIF", mode="I", duration=1000.0 / fps, loop=0)
    bar = None
    try:
        if progress is not None and len(states) > 20:
            from rich.progress import Progress

            bar = Progress(console=progress, transient=True)
            bar.start()
            task = bar.add_task(f"rendering {out.name}", total=len(states))
        for state in states:
            writer.append_data(renderer.draw(state))
            if bar is not None:
                bar.advance(task)
    finally:
        if bar is not None:
            bar.stop()
        writer.close()
        renderer.close()
    return out


def _have_ffmpeg() -> bool:
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return True


__all__ = [
    "FrameState",
    "Renderer",
    "animate_episode",
    "frame_rows",
    "frame_states",
    "render_frame",
]
