"""The rolling costmap: nav2's obstacle layer on the prior map (``planning.rolling_costmap``)."""

from __future__ import annotations

import numpy as np
import pytest

from hinav.config import validate
from hinav.core.lidar import Scan
from hinav.core.models import Footprint
from hinav.core.world import OccupancyGrid
from hinav.errors import InputError
from hinav.planning.costmap import (
    FREE,
    INSCRIBED,
    LETHAL,
    NO_INFORMATION,
    InflationConfig,
    inflate,
)
from hinav.planning.rolling_costmap import ObstacleLayerConfig, RollingCostmap, trace_scan

RES = 0.1  # [m]


def scan(x: float, y: float, angles: list[float], ranges: list[float], rmax: float = 5.0) -> Scan:
    """A scan from a sensor at ``(x, y)`` [m] heading along +x."""
    pose = np.array([x, y, 0.0])
    return Scan(
        time=0.0,
        pose=pose,
        sensor_pose=pose,
        angles=np.asarray(angles, dtype=float),
        ranges=np.asarray(ranges, dtype=float),
        range_max=rmax,
    )


def grid(data: np.ndarray) -> OccupancyGrid:
    return OccupancyGrid(data=np.asarray(data, dtype=np.int16), resolution=RES)


def cells(rows: np.ndarray, cols: np.ndarray) -> set[tuple[int, int]]:
    return {(int(r), int(c)) for r, c in zip(rows, cols, strict=True)}


LAYER = ObstacleLayerConfig(obstacle_max_range=1.0, raytrace_max_range=0.5)


def test_a_return_marks_its_cell_and_clears_the_cells_before_it() -> None:
    # the sensor at the centre of cell (5, 5); a return 0.4 m ahead along +x at x = 0.95
    out = trace_scan(scan(0.55, 0.55, [0.0], [0.4]), RES, (0.0, 0.0), (20, 20), LAYER)
    assert cells(out.mark_rows, out.mark_cols) == {(5, 9)}
    assert cells(out.clear_rows, out.clear_cols) == {(5, 5), (5, 6), (5, 7), (5, 8)}


def test_no_return_clears_to_the_raytrace_range_and_marks_nothing() -> None:
    # inf (nothing within range) upwards: clears 0.5 m, up to y = 1.05, that cell left out
    out = trace_scan(scan(0.55, 0.55, [0.5 * np.pi], [np.inf]), RES, (0.0, 0.0), (20, 20), LAYER)
    assert len(out.mark_rows) == 0
    assert cells(out.clear_rows, out.clear_cols) == {(r, 5) for r in range(5, 10)}
    ignored = ObstacleLayerConfig(
        obstacle_max_range=1.0, raytrace_max_range=0.5, inf_is_valid=False
    )
    out = trace_scan(scan(0.55, 0.55, [0.5 * np.pi], [np.inf]), RES, (0.0, 0.0), (20, 20), ignored)
    assert len(out.clear_rows) == 0


def test_a_return_beyond_the_marking_range_only_clears() -> None:
    # 1.2 m > obstacle_max_range 1.0 m; clearing stops at raytrace_max_range 0.5 m
    out = trace_scan(scan(0.55, 0.55, [0.0], [1.2]), RES, (0.0, 0.0), (20, 20), LAYER)
    assert len(out.mark_rows) == 0
    assert cells(out.clear_rows, out.clear_cols) == {(5, c) for c in range(5, 10)}


def test_min_ranges_leave_the_near_cells_alone() -> None:
    cfg = ObstacleLayerConfig(
        obstacle_max_range=1.0,
        obstacle_min_range=0.5,
        raytrace_max_range=0.5,
        raytrace_min_range=0.2,
    )
    out = trace_scan(scan(0.55, 0.55, [0.0, np.pi], [0.4, 0.3]), RES, (0.0, 0.0), (20, 20), cfg)
    assert len(out.mark_rows) == 0  # both returns nearer than 0.5 m
    cleared = cells(out.clear_rows, out.clear_cols)
    assert (5, 5) not in cleared and (5, 6) not in cleared  # within 0.2 m of the sensor
    assert (5, 7) in cleared and (5, 8) in cleared


def test_a_grazing_beam_does_not_clear_the_wall_it_runs_along() -> None:
    # a wall in row 10 (y in [1.0, 1.1)); a beam from 5 cm above its top face descends to
    # meet it 2.45 m on: Bresenham's line from the sensor's cell (11, 5) to the return's
    # cell (10, 30) steps into row 10 halfway and would clear the wall's cells there
    data = np.zeros((20, 40), dtype=np.int16)
    data[10, :] = 100
    cm = RollingCostmap(grid(data), Footprint.circle(0.15))
    before = cm.master.copy()
    dx, dy = 3.0 - 0.55, 1.1 - 1.15
    out = trace_scan(
        scan(0.55, 1.15, [np.arctan2(dy, dx)], [np.hypot(dx, dy)]),
        RES,
        (0.0, 0.0),
        (20, 40),
        ObstacleLayerConfig(raytrace_max_range=5.0),
    )
    assert set(out.clear_rows.tolist()) == {11}
    assert cells(out.mark_rows, out.mark_cols) == {(10, 30)}
    cm.update(scan(0.55, 1.15, [np.arctan2(dy, dx)], [np.hypot(dx, dy)]))
    assert np.array_equal(cm.master, before)  # the wall is whole


def test_clearing_removes_what_the_scan_marked_but_never_a_prior_wall() -> None:
    data = np.zeros((20, 40), dtype=np.int16)
    data[:, 35] = 100  # a wall of the prior map at x in [3.5, 3.6)
    cm = RollingCostmap(grid(data), Footprint.circle(0.15))
    cm.update(scan(0.55, 0.55, [0.0], [1.0]))  # an obstacle the prior does not know, x = 1.55
    assert cm.master[5, 15] == LETHAL and cm.obstacles[5, 15] == LETHAL
    assert cm.costs[5, 15] == LETHAL and cm.costs[5, 14] == INSCRIBED
    # it walked on: the next scan sees through its cell to the prior wall
    cm.update(scan(0.55, 0.55, [0.0], [2.95]))
    assert cm.obstacles[5, 15] == FREE and cm.master[5, 15] == FREE
    assert cm.costs[5, 14] == FREE
    assert np.all(cm.master[:, 35] == LETHAL)  # the return's cell: the prior wall, still there
    cm.update(scan(3.85, 0.55, [np.pi], [10.0], rmax=10.0))  # no return, through the wall
    assert np.all(cm.master[:, 35] == LETHAL)  # clearing never erases the static layer


def test_unknown_prior_cells_a_beam_crosses_become_free() -> None:
    data = np.full((20, 20), -1, dtype=np.int16)
    cm = RollingCostmap(
        grid(data), Footprint.circle(0.15), InflationConfig(track_unknown_space=True)
    )
    assert np.all(cm.costs == NO_INFORMATION)
    cm.update(scan(0.55, 0.55, [0.0], [0.4]))
    assert np.all(cm.costs[5, 5:9] != NO_INFORMATION) and cm.costs[5, 8] == INSCRIBED
    assert cm.master[5, 9] == LETHAL
    assert list(cm.master[5, 5:9]) == [FREE] * 4
    assert cm.master[6, 6] == NO_INFORMATION  # no beam crossed it


def test_windowed_reinflation_equals_inflating_the_whole_master() -> None:
    rng = np.random.default_rng(3)
    data = np.zeros((60, 80), dtype=np.int16)
    data[20:24, 10:60] = 100
    data[40:, 50:52] = 100
    cfg = InflationConfig(inflation_radius=0.4, cost_scaling_factor=5.0)
    fp = Footprint.circle(0.15)
    cm = RollingCostmap(grid(data), fp, cfg, ObstacleLayerConfig(obstacle_max_range=3.0))
    for _ in range(25):
        x, y = rng.uniform(0.5, 7.5), rng.uniform(0.5, 5.5)
        angles = np.linspace(-np.pi, np.pi, 90, endpoint=False)
        ranges = np.where(rng.random(90) < 0.3, rng.uniform(0.2, 3.5, 90), np.inf)
        cm.update(scan(x, y, list(angles), list(ranges), rmax=4.0))
        master = np.where(cm.master == LETHAL, 100, 0).astype(np.int16)
        whole = inflate(grid(master), fp, cfg)
        np.testing.assert_array_equal(cm.costs, whole.costs)
        near = whole.distance <= cfg.inflation_radius + RES
        np.testing.assert_allclose(cm.distance[near], whole.distance[near])
        assert np.all(cm.distance[~near] >= cfg.inflation_radius)


def test_bad_ranges_are_one_line_input_errors() -> None:
    with pytest.raises(InputError, match="obstacle_min_range must be below"):
        validate(ObstacleLayerConfig, {"obstacle_min_range": 3.0})
    with pytest.raises(InputError, match="raytrace_max_range"):
        validate(ObstacleLayerConfig, {"raytrace_max_range": -1.0})


def test_rays_past_the_map_edge_clear_the_same_cells_on_the_map() -> None:
    angles = list(np.linspace(-np.pi, np.pi, 37))
    ranges = [np.inf] * 37
    cfg = ObstacleLayerConfig(raytrace_max_range=30.0)
    small = trace_scan(scan(0.55, 0.75, angles, ranges, rmax=30.0), RES, (0.0, 0.0), (20, 20), cfg)
    big = trace_scan(
        scan(10.55, 10.75, angles, ranges, rmax=30.0), RES, (10.0, 10.0), (400, 400), cfg
    )
    on_map = (big.clear_rows < 20) & (big.clear_cols < 20)
    assert cells(small.clear_rows, small.clear_cols) == cells(
        big.clear_rows[on_map], big.clear_cols[on_map]
    )
    assert len(small.clear_rows) < 0.2 * len(big.clear_rows)  # traced no farther than the map


@pytest.mark.parametrize("seed", range(3))
def test_the_compiled_ray_tracing_clears_the_numpy_cells(seed: int) -> None:
    from hinav.core.compiled import use_compiled

    rng = np.random.default_rng(seed)
    cfg = ObstacleLayerConfig(
        obstacle_max_range=3.0, raytrace_max_range=4.0, raytrace_min_range=0.3
    )
    for _ in range(10):
        angles = np.linspace(-np.pi, np.pi, 181)
        ranges = np.where(rng.random(181) < 0.4, np.inf, rng.uniform(0.1, 6.0, 181))
        ranges[::17] = 1.0  # some returns exactly a whole number of cells away
        x, y = (float(v) for v in np.round(rng.uniform(0.5, 3.5, 2), rng.integers(1, 4)))
        s = scan(x, y, list(angles), list(ranges), rmax=5.0)
        with use_compiled(False):
            ref = trace_scan(s, RES, (0.0, 0.0), (40, 40), cfg)
        got = trace_scan(s, RES, (0.0, 0.0), (40, 40), cfg)
        np.testing.assert_array_equal(got.clear_rows, ref.clear_rows)
        np.testing.assert_array_equal(got.clear_cols, ref.clear_cols)
        assert len(ref.clear_rows) > 100
