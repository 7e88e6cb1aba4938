"""BARN loader: the cell->world mapping, geometry, paths, optimal times, scores, errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from hinav.core.path import Path as GeoPath
from hinav.errors import InputError
from hinav.io import barn

BARN = barn.barn_dir()
needs_data = pytest.mark.skipif(not BARN.is_dir(), reason=f"BARN data not found at {BARN}")


def test_cell_centres_follow_the_readme_mapping() -> None:
    np.testing.assert_allclose(barn.cell_centers(0, 0), [-4.425, 5.175])
    np.testing.assert_allclose(barn.cell_centers(29, 29), [-4.425 + 4.35, 5.175 + 4.35])
    np.testing.assert_allclose(barn.cell_centers(np.array([2, 10]), np.array([7, 0])), [
        [-4.425 + 0.30, 5.175 + 1.05],
        [-4.425 + 1.50, 5.175],
    ])  # fmt: skip
    rows, cols = np.meshgrid(np.arange(30), np.arange(30), indexing="ij")
    r, c = barn.world_to_cell(barn.cell_centers(rows, cols) + 0.07)
    np.testing.assert_array_equal(r, rows)
    np.testing.assert_array_equal(c, cols)


def test_challenge_score_by_hand() -> None:
    ot = 6.0
    assert barn.challenge_score(False, 10.0, ot) == 0.0
    assert barn.challenge_score(True, 6.0, ot) == pytest.approx(0.5)  # clipped up to 2 OT
    assert barn.challenge_score(True, 24.0, ot) == pytest.approx(0.25)
    assert barn.challenge_score(True, 100.0, ot) == pytest.approx(0.125)  # clipped to 8 OT
    assert barn.challenge_score(True, 18.0, ot, clip=4.0) == pytest.approx(0.25)
    assert barn.challenge_score(True, 30.0, ot, clip=4.0) == pytest.approx(0.2)


@needs_data
def test_a_known_obstacle_cell_is_a_cylinder_at_its_world_position() -> None:
    w = barn.load_world(0)
    rows, cols = np.nonzero(w.grid)
    tree = cKDTree(w.cylinders)
    # every obstacle cell (r, c) holds a cylinder at (-4.425 + 0.15 r, 5.175 + 0.15 c)
    d, _ = tree.query(barn.cell_centers(rows, cols))
    assert d.max() < 1e-6
    r, c = int(rows[len(rows) // 2]), int(cols[len(cols) // 2])
    x, y = -4.425 + 0.15 * r, 5.175 + 0.15 * c
    assert np.min(np.linalg.norm(w.cylinders - [x, y], axis=1)) < 1e-6
    # and a free cell holds none
    fr, fc = np.argwhere(w.grid == 0)[40]
    assert tree.query(barn.cell_centers(fr, fc))[0] >= 0.15 - 1e-9
    # field cylinders are exactly the grid's obstacles; the other 96 are the walls
    field = w.cylinders[w.cylinders[:, 1] > 5.1]
    assert len(field) == int(w.grid.sum())
    walls = w.cylinders[w.cylinders[:, 1] <= 5.1]
    assert len(walls) == 96
    assert np.sum(np.isclose(walls[:, 1], 0.075)) == 30  # the back wall
    assert np.sum(np.isclose(walls[:, 0], -4.425)) + np.sum(np.isclose(walls[:, 0], -0.075)) >= 66


@needs_data
@pytest.mark.parametrize("index", [0, 138, 204, 299])
def test_the_path_maps_into_free_space(index: int) -> None:
    w = barn.load_world(index)
    tree = cKDTree(w.cylinders)
    cells = barn.cell_centers(w.path_cells[:, 0], w.path_cells[:, 1])
    # BARN's C-space: the 5 x 5 block around every path cell is free
    assert tree.query(cells)[0].min() >= 3 * barn.CELL - 1e-9
    assert not w.grid[w.path_cells[:, 0], w.path_cells[:, 1]].any()
    for pts in (w.path_points, w.global_path_points):
        np.testing.assert_allclose(pts[0], barn.START[:2])
        np.testing.assert_allclose(pts[-1], barn.GOAL)
        samples = GeoPath(pts).resample(0.02).points
        clearance = tree.query(samples)[0] - barn.CYLINDER_RADIUS
        assert clearance.min() > 0.28  # [m] surface clearance along the whole path
    assert len(w.global_path_points) <= len(w.path_points)


@needs_data
def test_entry_and_exit_rows_are_pruned_from_the_global_path() -> None:
    w = barn.load_world(204)  # its A* path walks out along column 0 and back
    assert w.path_points[1][0] == pytest.approx(-3.975)
    gp = w.global_path_points
    np.testing.assert_allclose(gp[1], barn.cell_centers(11, 0))
    legs = np.diff(gp, axis=0)
    # no leg turns back by more than 90 degrees any more
    cosine = np.sum(legs[1:] * legs[:-1], axis=1)
    assert np.all(cosine >= -1e-9)


@needs_data
def test_optimal_times_match_the_index_for_all_worlds() -> None:
    index = barn.load_index()
    assert sorted(index) == list(range(300))
    for i in range(0, 300, 7):
        cells = barn.load_path_cells(i)
        assert barn.optimal_time(cells) == pytest.approx(index[i].optimal_time_runpy, abs=1e-4)
        assert barn.optimal_time(cells, barn.START_REPORT_TEST) == pytest.approx(
            index[i].optimal_time_reporttest, abs=1e-4
        )
        assert barn.load_world(i).optimal_time == pytest.approx(
            index[i].optimal_time_runpy, abs=1e-4
        )


@needs_data
def test_the_organisers_dwa_log() -> None:
    runs = barn.load_dwa_log()
    assert len(runs) == 500
    assert sorted({r.world for r in runs}) == list(range(0, 300, 6))
    index = barn.load_index()
    ok = [r for r in runs if r.success]
    # the last column is time / OT (report_test.py's OT), not a score
    ratio = np.array([r.time_s / r.time_ratio for r in ok])
    ot = np.array([index[r.world].optimal_time_reporttest for r in ok])
    np.testing.assert_allclose(ratio, ot, atol=5e-3)
    s = barn.summarize_dwa_log(runs, index)
    assert s["success"] == pytest.approx(0.85)
    assert s["collision"] == pytest.approx(0.056)
    assert s["timeout"] == pytest.approx(0.094)
    assert 0.150 < s["score_4ot"] < 0.170  # published: 0.158 - 0.169
    assert s["score"] >= s["score_4ot"]


# ------------------------------------------------------------------------ errors


@pytest.fixture
def barn_copy(tmp_path: Path) -> Path:
    """A minimal copy of the BARN folder (worlds 6 and 7) under ``tmp_path/barn``."""
    if not BARN.is_dir():
        pytest.skip(f"BARN data not found at {BARN}")
    dst = tmp_path / "barn"
    for sub, name in (
        ("derived/cylinders", "cylinders_{}.npy"),
        ("derived/grid_files", "grid_{}.npy"),
        ("original/path_files", "path_{}.npy"),
    ):
        (dst / sub).mkdir(parents=True)
        for i in (6, 7):
            shutil.copy(BARN / sub / name.format(i), dst / sub / name.format(i))
    shutil.copy(BARN / "derived" / "barn_index.csv", dst / "derived" / "barn_index.csv")
    (dst / "original" / "res_dwa_out.txt").write_text("6 1 0 0 20.0 3.5\n")
    return tmp_path


def test_missing_cylinder_file_is_named(barn_copy: Path) -> None:
    (barn_copy / "barn" / "derived" / "cylinders" / "cylinders_7.npy").unlink()
    assert barn.load_world(6, barn_copy).index == 6
    with pytest.raises(InputError, match=r"cylinders_7\.npy: BARN dataset file not found"):
        barn.load_world(7, barn_copy)


def test_malformed_arrays_are_named(barn_copy: Path) -> None:
    d = barn_copy / "barn"
    np.save(d / "derived" / "cylinders" / "cylinders_7.npy", np.zeros((4, 3)))
    with pytest.raises(InputError, match=r"cylinders_7\.npy: expected an \(N, 2\) array"):
        barn.load_cylinders(7, barn_copy)
    np.save(d / "derived" / "grid_files" / "grid_7.npy", np.full((30, 30), 2, dtype=np.uint8))
    with pytest.raises(InputError, match=r"grid_7\.npy: grid cells must be 0"):
        barn.load_grid(7, barn_copy)
    np.save(d / "original" / "path_files" / "path_7.npy", np.array([[0, 0], [40, 1]]))
    with pytest.raises(InputError, match=r"path_7\.npy: path cells must lie in the 30 x 30"):
        barn.load_path_cells(7, barn_copy)
    (d / "original" / "path_files" / "path_6.npy").write_bytes(b"not an npy file")
    with pytest.raises(InputError, match=r"path_6\.npy: cannot read"):
        barn.load_path_cells(6, barn_copy)
    with pytest.raises(InputError, match=r"world index must be in 0\.\.299"):
        barn.load_world(300, barn_copy)


def test_malformed_csv_and_log_rows_are_named(barn_copy: Path) -> None:
    csv_path = barn_copy / "barn" / "derived" / "barn_index.csv"
    lines = csv_path.read_text().splitlines()
    lines[2] = lines[2].split(",", 1)[0] + ",oops"  # world 1 with a broken second field
    csv_path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"barn_index\.csv: line 3: malformed row"):
        barn.load_index(barn_copy)
    log = barn_copy / "barn" / "original" / "res_dwa_out.txt"
    log.write_text("6 1 0 0 20.0 3.5\n12 1 0 x 20.0 3.5\n")
    with pytest.raises(InputError, match=r"res_dwa_out\.txt: line 2: expected"):
        barn.load_dwa_log(barn_copy)
    log.unlink()
    with pytest.raises(InputError, match=r"res_dwa_out\.txt: BARN dataset file not found"):
        barn.load_dwa_log(barn_copy)
