"""BARN (Benchmark for Autonomous Robot Navigation) worlds, paths and the challenge score.

Reads the copy of BARN in ``<data>/barn`` (see its README; where it is found:
:mod:`hinav.io.datasets`): for world ``i`` in 0..299

* ``derived/cylinders/cylinders_{i}.npy``: ``(N, 2)`` world-frame centres [m] of every
  Gazebo cylinder of ``world_i.world`` (radius 0.075 m), the 96 containment-wall
  cylinders included; the exact geometry the simulator uses;
* ``derived/grid_files/grid_{i}.npy``: the ``(30, 30)`` occupancy grid rebuilt from those
  cylinders (1 = obstacle), in the indexing of the path files;
* ``original/path_files/path_{i}.npy``: the organisers' A* path, ``(n, 2)`` ``(row, col)``
  cells of that grid from column 0 (entry) to column 29 (exit);
* ``derived/barn_index.csv``: per-world path length and optimal time;
* ``original/res_dwa_out.txt``: the organisers' DWA runs in Gazebo.

**Frames.** Everything is in the Gazebo world frame. Cell ``(r, c)`` of the grid has its
centre at ``x = -4.425 + 0.15 r``, ``y = 5.175 + 0.15 c`` [m] (:func:`cell_centers`):
every obstacle cell holds one cylinder inscribed in it. The path files are mapped to the
same cell centres, so the global path runs through the free cells the organisers' A*
chose. The challenge's own ``run.py`` maps path cells to ``(0.15 r - 4.575, 0.15 c +
5.075)`` instead (0.15 m / 0.10 m off the centres); that mapping is used only where the
challenge uses it, in the reference path length behind the optimal time
(:func:`reference_path_length`), so that our scores use the challenge's numbers.

**Task.** Start ``(-2.25, 3.0, pi/2)`` (``run.py`` on main), goal ``(-2.25, 13.0)``;
success is coming within 1 m of the goal before 100 s without a collision. Score
(:func:`challenge_score`): ``success * OT / clip(t, k OT, 8 OT)`` with ``OT = reference
path length / 2 m/s`` and ``k = 2`` (current) or 4 (older releases).

Every problem with a file (missing, unreadable, wrong shape or values, a malformed CSV
row) is an :class:`~hinav.errors.InputError` that names the file (and the line).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np

from hinav._types import FloatArray, IntArray
from hinav.errors import InputError
from hinav.io.datasets import DATA_DIR_ENV, dataset_dir

N_WORLDS: Final = 300
"""Static BARN worlds 0..299 (DynaBARN's 300..359 need Gazebo plugins: not supported)."""
GRID_SIZE: Final = 30
"""The grid is 30 x 30 cells."""
CELL: Final = 0.15
"""Grid cell size [m]."""
CYLINDER_RADIUS: Final = 0.075
"""Radius of every BARN cylinder [m]."""
GRID_X0: Final = -4.425
"""x [m] of the centre of row 0."""
GRID_Y0: Final = 5.175
"""y [m] of the centre of column 0."""
START: Final = (-2.25, 3.0, math.pi / 2.0)
"""Start pose (x [m], y [m], yaw [rad]) in the world frame (run.py on main)."""
START_REPORT_TEST: Final = (-2.0, 3.0)
"""Start position [m] of older revisions and report_test.py."""
GOAL: Final = (-2.25, 13.0)
"""Goal position [m]: (0, 10) relative to the start."""
GOAL_TOLERANCE: Final = 1.0
"""Success radius around the goal [m]."""
TIME_LIMIT: Final = 100.0
"""Episode time limit [s]."""
REFERENCE_SPEED: Final = 2.0
"""Speed [m/s] behind the optimal time: OT = reference path length / 2 m/s."""
CLIP_CURRENT: Final = 2.0
"""Lower clip of the current score, in multiples of OT (run.py since 2024-02-04)."""
CLIP_OLD: Final = 4.0
"""Lower clip of the older score (2022-04-05 on), in multiples of OT."""
CLIP_HIGH: Final = 8.0
"""Upper clip of both scores, in multiples of OT."""
_RUNPY_X0: Final = -4.575  # [m] path_coord_to_gazebo_coord: x = 0.15 r - 4.575
_RUNPY_Y0: Final = 5.075  # [m] ... y = 0.15 c + 5.075


def shared_data_dir() -> Path:
    """The data root that holds (or would hold) BARN: ``barn_dir().parent``.

    Kept for callers that want one folder; the datasets are looked up one by one
    (:func:`hinav.io.datasets.find_dataset`: ``$HINAV_DATA_DIR``, the ``hinav-benchmarks``
    package, ``../shared/data``).
    """
    return dataset_dir("barn").parent


def dataset_csv_rows(
    path: Path, columns: Sequence[str], dataset: str
) -> Iterator[tuple[int, dict[str, str]]]:
    """The rows of a dataset's CSV file with their line numbers, once the file and its
    ``columns`` are known to be there.

    Raises:
        InputError: The file is missing (``"{dataset} dataset file not found"``) or lacks
            some of ``columns`` (both naming the file).
    """
    if not path.is_file():
        raise InputError(f"{dataset} dataset file not found", source=path)
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in columns if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(f"missing column(s) {', '.join(missing)}", source=path)
        for row in reader:
            yield reader.line_num, row


def barn_dir(root: Path | str | None = None) -> Path:
    """The BARN folder: ``root / "barn"``, by default where
    :func:`hinav.io.datasets.find_dataset` finds it (it may not exist)."""
    return Path(root) / "barn" if root is not None else dataset_dir("barn")


def _check_index(index: int) -> int:
    if isinstance(index, bool) or not isinstance(index, int | np.integer):
        raise InputError(f"a BARN world index is an integer, got {index!r}", field="world")
    if not 0 <= int(index) < N_WORLDS:
        raise InputError(
            f"BARN world index must be in 0..{N_WORLDS - 1}, got {index}", field="world"
        )
    return int(index)


def _load_npy(path: Path) -> np.ndarray:
    if not path.is_file():
        raise InputError("BARN dataset file not found", source=path)
    try:
        return np.asarray(np.load(path, allow_pickle=False))
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"cannot read the .npy array: {exc}", source=path) from None


# --------------------------------------------------------------------------- frames


def cell_centers(rows: IntArray | int, cols: IntArray | int) -> FloatArray:
    """World positions ``(..., 2)`` [m] of the centres of grid cells ``(rows, cols)``."""
    r = np.asarray(rows, dtype=float)
    c = np.asarray(cols, dtype=float)
    return np.stack([GRID_X0 + CELL * r, GRID_Y0 + CELL * c], axis=-1)


def world_to_cell(points: FloatArray) -> tuple[IntArray, IntArray]:
    """``(row, col)`` of the cells holding world points ``(..., 2)`` [m] (may be out of
    range): the inverse of :func:`cell_centers`."""
    p = np.asarray(points, dtype=float)
    row = np.floor((p[..., 0] - GRID_X0) / CELL + 0.5).astype(np.int64)
    col = np.floor((p[..., 1] - GRID_Y0) / CELL + 0.5).astype(np.int64)
    return row, col


# --------------------------------------------------------------------------- files


def load_cylinders(index: int, root: Path | str | None = None) -> FloatArray:
    """Centres ``(N, 2)`` [m] of every cylinder of world ``index`` (walls included).

    Raises:
        InputError: The file is missing or unreadable, or not a finite ``(N, 2)`` array.
    """
    i = _check_index(index)
    path = barn_dir(root) / "derived" / "cylinders" / f"cylinders_{i}.npy"
    arr = _load_npy(path)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
        raise InputError(f"expected an (N, 2) array of centres, got shape {arr.shape}", source=path)
    if not np.issubdtype(arr.dtype, np.number) or not np.all(np.isfinite(arr)):
        raise InputError("cylinder centres must be finite numbers", source=path)
    return np.asarray(arr, dtype=float)


def load_grid(index: int, root: Path | str | None = None) -> np.ndarray:
    """The ``(30, 30)`` ``uint8`` grid of world ``index``: ``grid[r, c]`` 1 = obstacle.

    Raises:
        InputError: The file is missing or unreadable, or not a 30 x 30 array of 0/1.
    """
    i = _check_index(index)
    path = barn_dir(root) / "derived" / "grid_files" / f"grid_{i}.npy"
    arr = _load_npy(path)
    if arr.shape != (GRID_SIZE, GRID_SIZE):
        raise InputError(f"expected a (30, 30) grid, got shape {arr.shape}", source=path)
    if not np.issubdtype(arr.dtype, np.number) or not np.all(np.isin(arr, (0, 1))):
        raise InputError("grid cells must be 0 (free) or 1 (obstacle)", source=path)
    return np.asarray(arr, dtype=np.uint8)


def load_path_cells(index: int, root: Path | str | None = None) -> IntArray:
    """The organisers' A* path of world ``index``: ``(n, 2)`` ``(row, col)`` cells.

    Raises:
        InputError: The file is missing or unreadable, or not an ``(n, 2)`` integer array
            of cells inside the grid.
    """
    i = _check_index(index)
    path = barn_dir(root) / "original" / "path_files" / f"path_{i}.npy"
    arr = _load_npy(path)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 2:
        raise InputError(f"expected an (n, 2) array of cells, got shape {arr.shape}", source=path)
    if not np.issubdtype(arr.dtype, np.integer):
        raise InputError(f"path cells must be integers, got dtype {arr.dtype}", source=path)
    if arr.min() < 0 or arr.max() >= GRID_SIZE:
        raise InputError("path cells must lie in the 30 x 30 grid", source=path)
    return np.asarray(arr, dtype=np.int64)


# --------------------------------------------------------------------------- the task


def reference_path_length(
    cells: IntArray, start: tuple[float, float] = (START[0], START[1])
) -> float:
    """The challenge's reference path length [m] behind the optimal time.

    As ``run.py`` computes it: the polyline start, the path cells mapped by its
    ``path_coord_to_gazebo_coord`` (``(0.15 r - 4.575, 0.15 c + 5.075)``), goal, where the
    goal is ``(0, 10)`` relative to the start.

    Args:
        cells: ``(n, 2)`` ``(row, col)`` path cells.
        start: Start position [m]: :data:`START` (run.py) or :data:`START_REPORT_TEST`.
    """
    c = np.asarray(cells, dtype=float)
    pts = np.column_stack([CELL * c[:, 0] + _RUNPY_X0, CELL * c[:, 1] + _RUNPY_Y0])
    s = np.asarray(start, dtype=float)
    poly = np.vstack([s[None], pts, (s + np.array([0.0, 10.0]))[None]])
    return float(np.sum(np.linalg.norm(np.diff(poly, axis=0), axis=1)))


def optimal_time(cells: IntArray, start: tuple[float, float] = (START[0], START[1])) -> float:
    """OT [s] = :func:`reference_path_length` / 2 m/s."""
    return reference_path_length(cells, start) / REFERENCE_SPEED


def challenge_score(
    success: bool, time_s: float, optimal_time_s: float, clip: float = CLIP_CURRENT
) -> float:
    """The BARN score of one run: ``success * OT / clip(t, clip * OT, 8 * OT)``.

    Args:
        success: Whether the run succeeded.
        time_s: The run's time [s].
        optimal_time_s: OT [s].
        clip: Lower clip in multiples of OT: 2 (current) or 4 (older releases).

    Returns:
        0 for a failure, else between ``1/8`` and ``1/clip``.
    """
    if not success:
        return 0.0
    ot = float(optimal_time_s)
    return ot / float(np.clip(float(time_s), clip * ot, CLIP_HIGH * ot))


@dataclass(frozen=True)
class BarnWorld:
    """One BARN world, loaded.

    Attributes:
        index: World index 0..299.
        cylinders: ``(N, 2)`` centres [m] of all cylinders (radius :data:`CYLINDER_RADIUS`).
        grid: ``(30, 30)`` ``uint8`` occupancy (1 = obstacle), ``grid[row, col]``.
        path_cells: ``(n, 2)`` ``(row, col)`` cells of the organisers' A* path.
    """

    index: int
    cylinders: FloatArray
    grid: np.ndarray
    path_cells: IntArray

    @property
    def path_points(self) -> FloatArray:
        """The global path ``(M, 2)`` [m]: start, the path cells' centres, goal (consecutive
        duplicates dropped: every path file repeats its first cell)."""
        inner = cell_centers(self.path_cells[:, 0], self.path_cells[:, 1])
        pts = np.vstack([np.asarray(START[:2])[None], inner, np.asarray(GOAL)[None]])
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
        return np.asarray(pts[keep])

    @property
    def global_path_points(self) -> FloatArray:
        """The global path ``(M, 2)`` [m] a robot is given: :attr:`path_points` without the
        cells the A* path walks *along* the entry column (column 0) before it turns into
        the field, and along the exit column (29) after leaving it.

        Those cells make the path double back on itself at an acute angle (world 204: out
        to x = -3.98 along the entry row and back to -2.78) where a tracker cutting the
        corner projects onto the later leg and swerves; the start and goal now join the
        last entry cell and the first exit cell directly. The joining segments cross only
        the free containment box (y < 5.1) and the open ground (y > 9.6); near the field
        they end in the 5 x 5 free block around their path cell (BARN's C-space).
        """
        cells = self.path_cells
        first_col, last_col = cells[:, 1] == 0, cells[:, 1] == GRID_SIZE - 1
        j = 0
        while j + 1 < len(cells) and first_col[j + 1]:
            j += 1
        k = len(cells) - 1
        while k - 1 > j and last_col[k - 1]:
            k -= 1
        inner = cell_centers(cells[j : k + 1, 0], cells[j : k + 1, 1])
        return np.vstack([np.asarray(START[:2])[None], inner, np.asarray(GOAL)[None]])

    @property
    def optimal_time(self) -> float:
        """OT [s] with run.py's conventions (start (-2.25, 3))."""
        return optimal_time(self.path_cells)

    @property
    def optimal_time_report_test(self) -> float:
        """OT [s] with report_test.py's start (-2, 3)."""
        return optimal_time(self.path_cells, START_REPORT_TEST)


def load_world(index: int, root: Path | str | None = None) -> BarnWorld:
    """Load world ``index``'s cylinders, grid and path (see the module docstring)."""
    i = _check_index(index)
    return BarnWorld(
        index=i,
        cylinders=load_cylinders(i, root),
        grid=load_grid(i, root),
        path_cells=load_path_cells(i, root),
    )


# --------------------------------------------------------------------------- tables


@dataclass(frozen=True)
class IndexRow:
    """One row of ``barn_index.csv``.

    Attributes:
        world: World index.
        fill_ratio: Share of the inner field that is obstacle [-].
        path_length_runpy: Reference path length from (-2.25, 3) [m].
        optimal_time_runpy: OT from (-2.25, 3) [s].
        path_length_reporttest: Reference path length from (-2, 3) [m].
        optimal_time_reporttest: OT from (-2, 3) [s].
    """

    world: int
    fill_ratio: float
    path_length_runpy: float
    optimal_time_runpy: float
    path_length_reporttest: float
    optimal_time_reporttest: float


_INDEX_COLUMNS: Final = (
    "world_idx",
    "fill_ratio_inner",
    "path_length_m_runpy",
    "optimal_time_s_runpy",
    "path_length_m_reporttest",
    "optimal_time_s_reporttest",
)


def load_index(root: Path | str | None = None) -> dict[int, IndexRow]:
    """``barn_index.csv`` by world index.

    Raises:
        InputError: The file is missing, a column is missing, or a row is malformed (the
            message names the line).
    """
    path = barn_dir(root) / "derived" / "barn_index.csv"
    out: dict[int, IndexRow] = {}
    for line, row in dataset_csv_rows(path, _INDEX_COLUMNS, "BARN"):
        try:
            w, f, lr, tr, lt, tt = (row[c] for c in _INDEX_COLUMNS)
            item = IndexRow(int(w), float(f), float(lr), float(tr), float(lt), float(tt))
        except (TypeError, ValueError):
            raise InputError(f"line {line}: malformed row {row!r}", source=path) from None
        if not 0 <= item.world < N_WORLDS or item.world in out:
            raise InputError(f"line {line}: bad or repeated world {item.world}", source=path)
        out[item.world] = item
    return out


@dataclass(frozen=True)
class DwaRun:
    """One run of the organisers' DWA in Gazebo (``res_dwa_out.txt``).

    Attributes:
        world: World index.
        success, collided, timeout: Outcome flags.
        time_s: Run time [s].
        time_ratio: The file's last column. In this log it is the run time over OT with
            report_test.py's start (-2, 3) (checked: it matches to 1e-3 s), or 0 for a
            failed run; it is not the score.
    """

    world: int
    success: bool
    collided: bool
    timeout: bool
    time_s: float
    time_ratio: float


def load_dwa_log(root: Path | str | None = None) -> list[DwaRun]:
    """The organisers' DWA runs (``original/res_dwa_out.txt``, 6 columns per line:
    ``world success collided timeout time last``).

    Raises:
        InputError: The file is missing or a line is malformed (the message names it).
    """
    path = barn_dir(root) / "original" / "res_dwa_out.txt"
    if not path.is_file():
        raise InputError("BARN dataset file not found", source=path)
    runs: list[DwaRun] = []
    for n, text in enumerate(path.read_text().splitlines(), start=1):
        if not text.strip():
            continue
        parts = text.split()
        try:
            if len(parts) != 6:
                raise ValueError
            world, succ, coll, tout = (int(p) for p in parts[:4])
            time_s, ratio = float(parts[4]), float(parts[5])
            if not (0 <= world < N_WORLDS and {succ, coll, tout} <= {0, 1}):
                raise ValueError
            if not (math.isfinite(time_s) and math.isfinite(ratio)):
                raise ValueError
        except ValueError:
            raise InputError(
                f"line {n}: expected 'world success collided timeout time ratio', got {text!r}",
                source=path,
            ) from None
        runs.append(DwaRun(world, bool(succ), bool(coll), bool(tout), time_s, ratio))
    if not runs:
        raise InputError("no runs in the file", source=path)
    return runs


def summarize_dwa_log(runs: list[DwaRun], index: dict[int, IndexRow]) -> dict[str, float]:
    """Success, collision and timeout rates and the mean scores of the organisers' DWA runs.

    Scores use OT of ``barn_index.csv`` with run.py's start (``optimal_time_runpy``) and
    the two clips; the mean is over worlds of the mean over each world's runs (the
    challenge's benchmark number).

    Returns:
        ``{"runs", "worlds", "success", "collision", "timeout", "score", "score_4ot"}``.
    """
    by_world: dict[int, list[DwaRun]] = {}
    for r in runs:
        by_world.setdefault(r.world, []).append(r)
    scores2, scores4 = [], []
    for w, rs in by_world.items():
        ot = index[w].optimal_time_runpy
        scores2.append(
            np.mean([challenge_score(r.success, r.time_s, ot, CLIP_CURRENT) for r in rs])
        )
        scores4.append(np.mean([challenge_score(r.success, r.time_s, ot, CLIP_OLD) for r in rs]))
    n = len(runs)
    return {
        "runs": float(n),
        "worlds": float(len(by_world)),
        "success": sum(r.success for r in runs) / n,
        "collision": sum(r.collided for r in runs) / n,
        "timeout": sum(r.timeout for r in runs) / n,
        "score": float(np.mean(scores2)),
        "score_4ot": float(np.mean(scores4)),
    }


__all__ = [
    "CELL",
    "CYLINDER_RADIUS",
    "DATA_DIR_ENV",
    "GOAL",
    "N_WORLDS",
    "START",
    "BarnWorld",
    "DwaRun",
    "IndexRow",
    "barn_dir",
    "cell_centers",
    "challenge_score",
    "dataset_csv_rows",
    "load_cylinders",
    "load_dwa_log",
    "load_grid",
    "load_index",
    "load_path_cells",
    "load_world",
    "optimal_time",
    "reference_path_length",
    "shared_data_dir",
    "summarize_dwa_log",
    "world_to_cell",
]
