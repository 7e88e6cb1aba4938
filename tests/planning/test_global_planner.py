"""Global planner: optimality against an independent Dijkstra, failures, smoothing, speed."""

from __future__ import annotations

import heapq
import itertools
import math
from pathlib import Path as FsPath

import numpy as np
import pytest

from hinav.config import validate
from hinav.core.models import Footprint
from hinav.core.path import Path
from hinav.core.world import OccupancyGrid
from hinav.errors import InputError, PlanningError
from hinav.planning.costmap import (
    INSCRIBED,
    LETHAL,
    NO_INFORMATION,
    Costmap,
    InflationConfig,
    inflate,
)
from hinav.planning.global_planner import (
    GlobalPlannerConfig,
    plan_global_path,
    plan_grid_path,
    plan_path,
)
from hinav.planning.smoothing import evaluate_segments

RES = 0.1
TB3_MAP = FsPath("/work/shared/data/ros_maps/nav2/turtlebot3_world.yaml")


def costmap_from(
    costs: np.ndarray, resolution: float = RES, origin: tuple[float, float] = (0.0, 0.0)
) -> Costmap:
    return Costmap(
        costs=np.asarray(costs, dtype=np.uint8),
        distance=np.zeros(np.shape(costs)),
        resolution=resolution,
        origin=origin,
    )


def centre(cm: Costmap, row: int, col: int) -> np.ndarray:
    return cm.cell_centers(row, col)


def reference_dijkstra(
    costs: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    weight: float = 2.0,
    allow_unknown: bool = True,
    connectivity: int = 8,
    resolution: float = RES,
) -> float:
    """Textbook Dijkstra over the cell graph, written independently of the planner."""
    h, w = costs.shape

    def passable(r: int, c: int) -> bool:
        if not (0 <= r < h and 0 <= c < w):
            return False
        v = int(costs[r, c])
        if v == 255:
            return allow_unknown
        return v < 253

    moves = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    if connectivity == 8:
        moves += [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if (r, c) == goal:
            return d
        if d > best[(r, c)]:
            continue
        for dr, dc in moves:
            nr, nc = r + dr, c + dc
            if not passable(nr, nc):
                continue
            if dr and dc and not (passable(r + dr, c) and passable(r, c + dc)):
                continue
            step = resolution * math.hypot(dr, dc) * (1 + weight * int(costs[nr, nc]) / 252)
            if d + step < best.get((nr, nc), math.inf):
                best[(nr, nc)] = d + step
                heapq.heappush(heap, (d + step, (nr, nc)))
    return math.inf


def cells_cost(
    cm: Costmap, cells: np.ndarray, weight: float, connectivity: int, allow_unknown: bool
) -> float:
    """Cost of a cell path by the definition; also checks that it is a valid graph path."""

    def passable(r: int, c: int) -> bool:
        v = int(cm.costs[r, c])
        return allow_unknown if v == NO_INFORMATION else v < INSCRIBED

    total = 0.0
    for (r0, c0), (r1, c1) in itertools.pairwise(cells.tolist()):
        dr, dc = r1 - r0, c1 - c0
        assert max(abs(dr), abs(dc)) == 1
        if connectivity == 4:
            assert abs(dr) + abs(dc) == 1
        assert passable(r1, c1)
        if dr and dc:  # no corner cutting
            assert passable(r0 + dr, c0) and passable(r0, c0 + dc)
        total += cm.resolution * math.hypot(dr, dc) * (1 + weight * int(cm.costs[r1, c1]) / 252)
    return total


def random_costs(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    costs = rng.integers(0, 253, size=shape)
    u = rng.random(shape)
    costs[u < 0.15] = LETHAL
    costs[(u >= 0.15) & (u < 0.2)] = INSCRIBED
    costs[(u >= 0.2) & (u < 0.25)] = NO_INFORMATION
    return costs.astype(np.uint8)


def path_costs(cm: Costmap, points: np.ndarray) -> np.ndarray:
    return cm.cost_at(points)


# --------------------------------------------------------------------------- optimality


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize(
    ("weight", "allow_unknown", "connectivity"),
    [(2.0, True, 8), (0.0, True, 8), (5.0, False, 8), (2.0, True, 4)],
)
@pytest.mark.parametrize("search", ["dijkstra", "astar"])
def test_grid_search_is_optimal(
    seed: int, weight: float, allow_unknown: bool, connectivity: int, search: str
) -> None:
    rng = np.random.default_rng(seed)
    costs = random_costs(rng, (14, 17))
    costs[1, 1] = costs[12, 15] = 0
    cm = costmap_from(costs)
    cfg = GlobalPlannerConfig(
        cost_weight=weight, allow_unknown=allow_unknown, connectivity=connectivity, search=search
    )
    expected = reference_dijkstra(
        costs,
        (1, 1),
        (12, 15),
        weight=weight,
        allow_unknown=allow_unknown,
        connectivity=connectivity,
    )
    start, goal = centre(cm, 1, 1), centre(cm, 12, 15)
    if math.isinf(expected):
        with pytest.raises(PlanningError, match="no path"):
            plan_grid_path(cm, start, goal, cfg)
        return
    plan = plan_grid_path(cm, start, goal, cfg)
    assert plan.cost == pytest.approx(expected, rel=1e-9)
    replay = cells_cost(cm, plan.cells, weight, connectivity, allow_unknown)
    assert replay == pytest.approx(plan.cost, rel=1e-9)
    np.testing.assert_array_equal(plan.cells[0], [1, 1])
    np.testing.assert_array_equal(plan.cells[-1], [12, 15])


def test_some_random_cases_are_solvable() -> None:
    # guards the parametrised test above against testing only "no path" cases
    solvable = 0
    for seed in range(12):
        costs = random_costs(np.random.default_rng(seed), (14, 17))
        costs[1, 1] = costs[12, 15] = 0
        solvable += math.isfinite(reference_dijkstra(costs, (1, 1), (12, 15)))
    assert solvable >= 8


def test_cost_weight_trades_length_for_clearance() -> None:
    costs = np.zeros((11, 21), dtype=np.uint8)
    costs[3:8, 5:16] = 200  # an expensive patch on the straight line
    cm = costmap_from(costs)
    start, goal = centre(cm, 5, 1), centre(cm, 5, 19)
    through = plan_grid_path(cm, start, goal, GlobalPlannerConfig(cost_weight=0.0))
    around = plan_grid_path(cm, start, goal, GlobalPlannerConfig(cost_weight=5.0))
    assert (through.cells[:, 0] == 5).all()  # straight through the patch
    assert not (cm.costs[around.cells[:, 0], around.cells[:, 1]] == 200).any()


# --------------------------------------------------------------------------- geometry


def wall_with_gap() -> tuple[Costmap, np.ndarray, np.ndarray]:
    data = np.zeros((60, 60), dtype=np.int16)
    data[:, 30] = 100
    data[40:52, 30] = 0  # a 0.6 m gap at y in [2.0, 2.6] m (rows 40..51, res 0.05)
    grid = OccupancyGrid(data=data, resolution=0.05)
    cm = inflate(grid, Footprint.circle(0.1))
    return cm, np.array([0.5, 0.5]), np.array([2.5, 0.5])


def test_wall_forces_the_path_through_the_gap() -> None:
    cm, start, goal = wall_with_gap()
    path = plan_path(cm, start, goal)
    np.testing.assert_array_equal(path.points[0], start)
    np.testing.assert_array_equal(path.points[-1], goal)
    wall_x = 30.5 * 0.05
    i = int(np.argmin(np.abs(path.points[:, 0] - wall_x)))
    assert 2.0 <= path.points[i, 1] <= 2.6
    assert (path_costs(cm, path.points) < INSCRIBED).all()
    # it must cross the wall's line only once, in the gap
    side = np.sign(path.points[:, 0] - wall_x)
    assert np.count_nonzero(np.diff(side[side != 0])) == 1


def test_smoothed_path_is_collision_free_shorter_and_evenly_sampled() -> None:
    cm, start, goal = wall_with_gap()
    cfg = GlobalPlannerConfig(spacing=0.05)
    raw = plan_grid_path(cm, start, goal, cfg)
    path = plan_path(cm, start, goal, cfg)
    assert path.length <= raw.length + 1e-9
    assert path.length < raw.length - 0.05  # shortcuts did something
    assert (path_costs(cm, path.points) < INSCRIBED).all()
    # densely re-check the polyline between the samples too
    dense = path.resample(0.005).points
    assert (path_costs(cm, dense) < INSCRIBED).all()
    steps = np.linalg.norm(np.diff(path.points, axis=0), axis=1)
    assert steps.max() <= 0.05 + 1e-9
    # smoothing: the largest turn between consecutive samples is small
    heading = np.unwrap(np.arctan2(*np.diff(path.points, axis=0).T[::-1]))
    assert np.abs(np.diff(heading)).max() < np.radians(20)


def test_unsmoothed_path_follows_the_cells() -> None:
    cm, start, goal = wall_with_gap()
    cfg = GlobalPlannerConfig(smooth=False, spacing=0.02)
    raw = plan_grid_path(cm, start, goal, cfg)
    path = plan_path(cm, start, goal, cfg)
    # samples lie on the raw polyline (only the chords between them cut its corners)
    _, nearest = Path(raw.points).project_many(path.points)
    np.testing.assert_allclose(nearest, path.points, atol=1e-9)
    assert raw.length - 0.05 < path.length <= raw.length + 1e-9
    assert (path_costs(cm, path.points) < INSCRIBED).all()


@pytest.mark.parametrize("weight", [0.0, 2.0])
def test_hairpin_around_a_wall_end_stays_clear(weight: float) -> None:
    # with weight 0 the optimal path hugs the inscribed zone: cutting its corners blindly
    # would enter blocked cells
    data = np.zeros((60, 60), dtype=np.int16)
    data[:46, 30] = 100
    grid = OccupancyGrid(data=data, resolution=0.05)
    cm = inflate(grid, Footprint.circle(0.12))
    start, goal = np.array([1.2, 0.3]), np.array([1.9, 0.3])
    cfg = GlobalPlannerConfig(cost_weight=weight, spacing=0.03)
    raw = plan_grid_path(cm, start, goal, cfg)
    path = plan_path(cm, start, goal, cfg)
    assert (path_costs(cm, path.resample(0.002).points) < INSCRIBED).all()
    assert path.points[:, 1].max() > 2.3  # over the wall's end
    assert path.length < raw.length - 0.1  # smoothed, not the raw fallback
    heading = np.unwrap(np.arctan2(*np.diff(path.points, axis=0).T[::-1]))
    assert np.abs(np.diff(heading)).max() < np.radians(30)


def test_corner_cuts_respect_the_smoothing_cost_limit() -> None:
    data = np.zeros((60, 60), dtype=np.int16)
    data[:46, 30] = 100
    grid = OccupancyGrid(data=data, resolution=0.05)
    start, goal = np.array([1.2, 0.3]), np.array([1.9, 0.3])

    def peak_and_length(cm: Costmap, **changes: object) -> tuple[int, float]:
        path = plan_path(cm, start, goal, GlobalPlannerConfig(**changes))
        return int(cm.cost_at(path.resample(0.002).points).max()), path.length

    for fp in (Footprint.circle(0.12), Footprint.rectangle(0.3, 0.2)):
        cm = inflate(grid, fp)
        peak0, length0 = peak_and_length(cm, smoothing_iterations=0)
        strict_peak, strict_length = peak_and_length(cm, smoothing_cost_limit=1)
        assert strict_peak <= peak0  # cuts never entered costlier cells than they replaced
        assert strict_length < length0
        peak, length = peak_and_length(cm)  # default limit: the circumscribed cost
        assert peak <= max(peak0, cm.circumscribed_cost - 1)
        assert peak > peak0  # the default allows rounder corners, closer to the wall
        assert length < strict_length


def test_segment_through_a_grid_corner_touches_both_diagonal_cells() -> None:
    costs = np.zeros((2, 2), dtype=np.uint8)
    costs[0, 1] = costs[1, 0] = LETHAL
    cm = costmap_from(costs)
    blocked = costs >= INSCRIBED
    a = np.array([[0.05, 0.05], [0.05, 0.05]])
    b = np.array([[0.15, 0.15], [0.05, 0.09]])  # through the shared corner; inside (0, 0)
    hits, cost, peak = evaluate_segments(cm, blocked, np.ones((2, 2)), a, b)
    np.testing.assert_array_equal(hits, [True, False])
    np.testing.assert_allclose(cost, [0.1 * math.sqrt(2), 0.04])
    np.testing.assert_array_equal(peak, [LETHAL, 0])


@pytest.mark.parametrize("weight", [0.0, 2.0])
@pytest.mark.parametrize("seed", range(6))
def test_smoothing_never_enters_blocked_cells_on_cluttered_maps(seed: int, weight: float) -> None:
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((80, 80)) < 0.02, 100, 0).astype(np.int16)
    data[:4, :4] = 0
    data[-4:, -4:] = 0
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(-1.0, 3.0))
    cm = inflate(grid, Footprint.circle(0.08), InflationConfig(inflation_radius=0.3))
    start = cm.cell_centers(1, 1) + np.array([0.013, -0.007])
    goal = cm.cell_centers(78, 78)
    cfg = GlobalPlannerConfig(cost_weight=weight)
    try:
        raw = plan_grid_path(cm, start, goal, cfg)
    except PlanningError:
        pytest.skip("this random map has no path")
    path = plan_path(cm, start, goal, cfg)
    assert path.length <= raw.length + 1e-9
    assert (path_costs(cm, path.resample(0.005).points) < INSCRIBED).all()
    np.testing.assert_array_equal(path.points[0], start)
    np.testing.assert_array_equal(path.points[-1], goal)


# --------------------------------------------------------------------------- failures


def test_start_or_goal_in_obstacle_is_named() -> None:
    cm, start, goal = wall_with_gap()
    in_wall = np.array([30.5 * 0.05, 0.5])
    with pytest.raises(PlanningError, match=r"^start \(1\.525, 0\.500\) is in an obstacle"):
        plan_path(cm, in_wall, goal)
    with pytest.raises(PlanningError, match=r"^goal \(1\.525, 0\.500\) is in an obstacle"):
        plan_path(cm, start, in_wall)
    near_wall = np.array([30.5 * 0.05 - 0.1, 0.5])  # inscribed zone (cost 253)
    with pytest.raises(PlanningError, match=r"goal .* is in an obstacle \(cost 253\)"):
        plan_path(cm, start, near_wall)


def test_outside_the_map() -> None:
    cm, start, _ = wall_with_gap()
    with pytest.raises(PlanningError, match=r"goal \(5\.000, 1\.000\) is outside the map"):
        plan_path(cm, start, np.array([5.0, 1.0]))
    with pytest.raises(PlanningError, match=r"start .* is outside the map"):
        plan_path(cm, np.array([-0.01, 1.0]), start)


def test_enclosed_goal_has_no_path() -> None:
    data = np.zeros((40, 40), dtype=np.int16)
    data[20:31, 20] = data[20:31, 30] = 100
    data[20, 20:31] = data[30, 20:31] = 100
    cm = inflate(OccupancyGrid(data=data, resolution=0.05), Footprint.circle(0.05))
    goal = cm.cell_centers(25, 25)
    with pytest.raises(PlanningError, match=r"^no path from start \(0\.100, 0\.100\) to goal"):
        plan_path(cm, np.array([0.1, 0.1]), goal)


def test_unknown_space_follows_allow_unknown() -> None:
    costs = np.zeros((10, 30), dtype=np.uint8)
    costs[:, 10:20] = NO_INFORMATION  # the only way across is unknown
    cm = costmap_from(costs)
    start, goal = centre(cm, 5, 2), centre(cm, 5, 27)
    path = plan_path(cm, start, goal, GlobalPlannerConfig(allow_unknown=True))
    assert path.length == pytest.approx(2.5)
    with pytest.raises(PlanningError, match="no path"):
        plan_path(cm, start, goal, GlobalPlannerConfig(allow_unknown=False))
    with pytest.raises(PlanningError, match=r"goal .* is in unknown space"):
        plan_path(cm, start, centre(cm, 5, 15), GlobalPlannerConfig(allow_unknown=False))


def test_start_equal_goal_and_same_cell() -> None:
    cm, start, _ = wall_with_gap()
    with pytest.raises(PlanningError, match="coincide"):
        plan_path(cm, start, start.copy())
    near = start + np.array([0.01, 0.015])  # same 5 cm cell
    plan = plan_grid_path(cm, start, near)
    assert len(plan.cells) == 1 and plan.cost == 0.0
    path = plan_path(cm, start, near)
    np.testing.assert_array_equal(path.points[0], start)
    np.testing.assert_array_equal(path.points[-1], near)
    assert path.length == pytest.approx(float(np.linalg.norm(near - start)))


def test_lethal_cost_threshold_is_configurable() -> None:
    costs = np.zeros((9, 21), dtype=np.uint8)
    costs[:, 10] = 100
    costs[0, 10] = 0
    cm = costmap_from(costs)
    start, goal = centre(cm, 4, 2), centre(cm, 4, 18)
    straight = plan_grid_path(cm, start, goal, GlobalPlannerConfig(cost_weight=0.0))
    assert (straight.cells[:, 0] == 4).all()
    detour = plan_grid_path(cm, start, goal, GlobalPlannerConfig(cost_weight=0.0, lethal_cost=100))
    assert 0 in detour.cells[:, 0]  # forced through the one cheap cell


# --------------------------------------------------------------------------- wrappers


def test_plan_global_path_with_poses_and_polygon_footprint() -> None:
    data = np.zeros((60, 60), dtype=np.int16)
    data[:, 30] = 100
    data[40:50, 30] = 0
    grid = OccupancyGrid(data=data, resolution=0.05)
    fp = Footprint.rectangle(0.3, 0.2)
    path = plan_global_path(grid, fp, np.array([0.5, 0.5, 1.0]), np.array([2.5, 0.5, -2.0]))
    np.testing.assert_array_equal(path.points[0], [0.5, 0.5])
    np.testing.assert_array_equal(path.points[-1], [2.5, 0.5])
    cm = inflate(grid, fp)
    assert (cm.cost_at(path.points) < INSCRIBED).all()


def test_config_validation() -> None:
    cfg = GlobalPlannerConfig()
    assert cfg.allow_unknown is True
    assert cfg.cost_weight == 2.0
    assert cfg.lethal_cost == INSCRIBED
    assert cfg.connectivity == 8
    for bad in ({"connectivity": 6}, {"spacing": 0.0}, {"cost_weight": -1.0}, {"lethal": 3}):
        with pytest.raises(InputError):
            validate(GlobalPlannerConfig, bad)
    for name, field in GlobalPlannerConfig.model_fields.items():
        assert field.description and field.description.endswith("]."), name


def test_bad_point_shape_is_rejected() -> None:
    cm, start, goal = wall_with_gap()
    with pytest.raises(ValueError, match="start"):
        plan_path(cm, np.zeros(4), goal)
    with pytest.raises(ValueError, match="goal"):
        plan_path(cm, start, np.array([np.nan, 1.0]))


# --------------------------------------------------------------------------- real map, speed


def test_turtlebot3_world_map() -> None:
    mapio = pytest.importorskip("hinav.io.mapio")
    if not TB3_MAP.exists():
        pytest.skip(f"{TB3_MAP} is not available")
    try:
        grid = mapio.load_map(TB3_MAP).grid
    except Exception as exc:  # the loader is being written concurrently
        pytest.skip(f"map loader not usable yet: {exc}")
    fp = Footprint.circle(0.22)
    start, goal = np.array([-2.0, -0.5]), np.array([2.0, 0.5])
    cm = inflate(grid, fp)
    raw = plan_grid_path(cm, start, goal)
    path = plan_global_path(grid, fp, start, goal)
    np.testing.assert_array_equal(path.points[0], start)
    np.testing.assert_array_equal(path.points[-1], goal)
    assert (cm.cost_at(path.resample(0.005).points) < INSCRIBED).all()
    assert path.length <= raw.length + 1e-9
    assert path.length >= float(np.linalg.norm(goal - start))
    # the pillar at the origin blocks the straight line: the path goes around it
    assert int(cm.cost_at(np.zeros(2))) >= INSCRIBED
    assert np.abs(path.points[:, 1]).max() > 0.3


def test_large_grid_far_corner_query() -> None:
    # speed is measured by `hinav perf` (global_plan_1000), not asserted here
    rng = np.random.default_rng(0)
    occupied = rng.random((1000, 1000)) < 0.003
    occupied[:50, :50] = occupied[-50:, -50:] = False
    grid = OccupancyGrid(data=np.where(occupied, 100, 0).astype(np.int16), resolution=0.05)
    cm = inflate(grid, Footprint.circle(0.1), InflationConfig(inflation_radius=0.3))
    start, goal = np.array([0.3, 0.3]), np.array([49.7, 49.7])
    path = plan_path(cm, start, goal)
    assert path.length == pytest.approx(math.hypot(49.4, 49.4), rel=0.05)
    assert (cm.cost_at(path.points) < INSCRIBED).all()


def _distance_to_box(points: np.ndarray, lo: tuple[float, float], hi: tuple[float, float]) -> float:
    dx = np.maximum(np.maximum(lo[0] - points[:, 0], points[:, 0] - hi[0]), 0.0)
    dy = np.maximum(np.maximum(lo[1] - points[:, 1], points[:, 1] - hi[1]), 0.0)
    return float(np.hypot(dx, dy).min())


def test_clearance_planner_keeps_the_margin_round_a_wall_end() -> None:
    """Without it the cheapest path hugs the wall's end at the inscribed radius; the local
    layer would call that path blocked (footprint plus margin) and never leave avoidance."""
    data = np.zeros((60, 60), dtype=np.int16)
    data[:46, 30] = 100  # the wall: x in [1.50, 1.55] m, y in [0, 2.30] m
    grid = OccupancyGrid(data=data, resolution=0.05)
    fp, margin = Footprint.circle(0.12), 0.1
    start, goal = np.array([1.2, 0.3]), np.array([1.9, 0.3])
    cfg = GlobalPlannerConfig(cost_weight=0.0, spacing=0.02)
    plain = plan_global_path(grid, fp, start, goal, config=cfg)
    kept = plan_global_path(grid, fp, start, goal, config=cfg, margin=margin)
    box = ((1.5, 0.0), (1.55, 2.3))
    d_plain = _distance_to_box(plain.resample(0.005).points, *box)
    d_kept = _distance_to_box(kept.resample(0.005).points, *box)
    assert d_plain < 0.12 + margin  # the plain plan passes within the margin
    assert d_kept >= 0.12 + margin - 1e-9  # this one keeps it everywhere
    assert kept.length < plain.length + 1.0  # still the way round the wall's end


def test_clearance_planner_falls_back_in_a_passage_narrower_than_the_margin() -> None:
    data = np.zeros((60, 60), dtype=np.int16)
    data[:, 30] = 100
    data[40:47, 30] = 0  # a 0.35 m gap: room for the 0.2 m robot, not for 2 x 0.1 m margin
    grid = OccupancyGrid(data=data, resolution=0.05)
    fp = Footprint.circle(0.1)
    start, goal = np.array([0.5, 0.5]), np.array([2.5, 0.5])
    kept = plan_global_path(grid, fp, start, goal, margin=0.1)
    plain = plan_global_path(grid, fp, start, goal)
    np.testing.assert_allclose(kept.points, plain.points)
    closed = data.copy()
    closed[40:47, 30] = 100
    with pytest.raises(PlanningError):  # and no path is still an error
        plan_global_path(OccupancyGrid(data=closed, resolution=0.05), fp, start, goal, margin=0.1)


@pytest.mark.parametrize("seed", range(4))
def test_compiled_segment_tracing_gives_the_numpy_floats(seed: int) -> None:
    from hinav.core.compiled import use_compiled

    rng = np.random.default_rng(seed)
    costs = rng.integers(0, 253, size=(30, 40)).astype(np.uint8)
    costs[rng.random(costs.shape) < 0.02] = LETHAL
    cm = Costmap(costs=costs, distance=np.zeros(costs.shape), resolution=0.05, origin=(-0.3, 0.2))
    blocked = costs >= INSCRIBED
    penalty = 1.0 + 2.0 * costs / 252.0
    # random segments, segments along grid lines and through grid corners, points
    a = np.vstack([rng.uniform(-0.5, 2.2, (40, 2)), np.round(rng.uniform(0, 1.5, (40, 2)), 2)])
    b = np.vstack([rng.uniform(-0.5, 2.2, (40, 2)), a[40:] + 0.05 * rng.integers(-8, 9, (40, 2))])
    b[-5:] = a[-5:]
    for pen, stop in ((penalty, False), (None, False), (penalty, True)):
        with use_compiled(False):
            ref = evaluate_segments(cm, blocked, pen, a, b)
        got = evaluate_segments(cm, blocked, pen, a, b, stop_at_hit=stop)
        np.testing.assert_array_equal(got[0], ref[0])
        clear = ~ref[0] if stop else np.ones(len(a), dtype=bool)  # stopped at the hit
        assert clear.sum() >= 10
        np.testing.assert_array_equal(got[1][clear], ref[1][clear])
        np.testing.assert_array_equal(got[2][clear], ref[2][clear])
