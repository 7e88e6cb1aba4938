"""Tests of the exact collision and clearance checks (hand-computed cases and brute force)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hinav.core.collision import (
    CONTACT_TOLERANCE,
    clearance,
    first_collision,
    footprint_collides,
    out_of_bounds,
    path_collides,
    points_clearance,
)
from hinav.core.geometry import (
    point_segment_distance,
    points_in_polygon,
    polygon_distance,
    segments_intersect,
    to_body,
    to_world,
)
from hinav.core.models import Footprint
from hinav.core.world import (
    CircleObstacle,
    MovingObstacle,
    OccupancyGrid,
    PolygonObstacle,
    Snapshot,
    World,
)

BOUNDS = (-50.0, -50.0, 50.0, 50.0)
RECT = Footprint.rectangle(1.0, 0.5)  # x in [-0.5, 0.5], y in [-0.25, 0.25]
L_SHAPE = Footprint(polygon=np.array([[-0.3, -0.2], [0.4, -0.2], [0.4, 0.0], [0.0, 0.0],
                                      [0.0, 0.3], [-0.3, 0.3]]))  # fmt: skip


def snap(**kwargs: object) -> Snapshot:
    return World(bounds=BOUNDS, **kwargs).snapshot(0.0)  # type: ignore[arg-type]


def box(x0: float, y0: float, x1: float, y1: float) -> PolygonObstacle:
    return PolygonObstacle(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))


def grid_with(cells: list[tuple[int, int]], shape=(20, 20), res=0.1, origin=(0.0, 0.0)):
    data = np.zeros(shape, dtype=np.int16)
    for r, c in cells:
        data[r, c] = 100
    return OccupancyGrid(data=data, resolution=res, origin=origin)


def pose(x: float, y: float, yaw: float = 0.0) -> np.ndarray:
    return np.array([x, y, yaw])


# --------------------------------------------------------------------------- references


def ref_polygon_polygon(p: np.ndarray, q: np.ndarray) -> float:
    """Distance between two simple polygons by brute force over all edge pairs."""
    if points_in_polygon(p[0], q) or points_in_polygon(q[0], p):
        return 0.0
    best = math.inf
    for i in range(len(p)):
        a1, b1 = p[i], p[(i + 1) % len(p)]
        for j in range(len(q)):
            a2, b2 = q[j], q[(j + 1) % len(q)]
            if segments_intersect(a1, b1, a2, b2):
                return 0.0
            best = min(
                best,
                float(point_segment_distance(a1, a2, b2)),
                float(point_segment_distance(b1, a2, b2)),
                float(point_segment_distance(a2, a1, b1)),
                float(point_segment_distance(b2, a1, b1)),
            )
    return best


def ref_footprint_polygon(fp: Footprint, at: np.ndarray, q: np.ndarray) -> float:
    """Distance of the footprint at ``at`` from the polygon ``q``, by brute force."""
    if fp.radius is not None:
        if points_in_polygon(at[:2], q):
            return 0.0
        return max(float(polygon_distance(at[:2], q)) - fp.radius, 0.0)
    assert fp.polygon is not None
    return ref_polygon_polygon(to_world(fp.polygon, at), q)


def cell_square(grid: OccupancyGrid, r: int, c: int) -> np.ndarray:
    x0 = grid.origin[0] + c * grid.resolution
    y0 = grid.origin[1] + r * grid.resolution
    s = grid.resolution
    return np.array([[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]])


def ref_grid(fp: Footprint, at: np.ndarray, grid: OccupancyGrid) -> float:
    rows, cols = np.nonzero(grid.occupied)
    d = [
        ref_footprint_polygon(fp, at, cell_square(grid, r, c))
        for r, c in zip(rows, cols, strict=True)
    ]
    return max(min(d, default=math.inf), 0.0)


def random_polygon(rng: np.random.Generator, centre: np.ndarray, scale: float) -> np.ndarray:
    n = int(rng.integers(3, 8))
    ang = (np.arange(n) + rng.uniform(-0.3, 0.3, n)) * 2 * math.pi / n
    rad = rng.uniform(0.3, 1.0, n) * scale
    return np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1) + centre


# --------------------------------------------------------------------------- discs


def test_circle_footprint_vs_disc_touching_and_apart() -> None:
    fp = Footprint.circle(0.3)
    touching = snap(circles=(CircleObstacle((1.0, 0.0), 0.7),))
    assert footprint_collides(fp, pose(0, 0), touching)
    assert clearance(fp, pose(0, 0), touching) == 0.0
    apart = snap(circles=(CircleObstacle((1.0, 0.0), 0.699),))
    assert not footprint_collides(fp, pose(0, 0), apart)
    assert clearance(fp, pose(0, 0), apart) == pytest.approx(0.001, abs=1e-12)
    deep = snap(circles=(CircleObstacle((0.1, 0.0), 0.7),))
    assert footprint_collides(fp, pose(0, 0), deep)
    assert clearance(fp, pose(0, 0), deep) == 0.0  # 0 in collision, never negative


@pytest.mark.parametrize(("delta", "collides"), [(1e-3, False), (-1e-3, True)])
def test_rotated_rectangle_corner_vs_disc(delta: float, collides: bool) -> None:
    # RECT at 45 deg: its corner (0.5, 0.25) is at R(45)(0.5, 0.25) in the world and the
    # corner's outward bisector (1, 1)/sqrt2 points along +y. The disc sits on it.
    yaw = math.pi / 4
    corner = to_world(np.array([0.5, 0.25]), pose(0, 0, yaw))
    r = 0.2
    centre = corner + np.array([0.0, r + delta])
    world = snap(circles=(CircleObstacle((float(centre[0]), float(centre[1])), r),))
    # the disc overlaps the circumscribed circle either way: only an exact test can tell
    assert np.linalg.norm(centre) < RECT.circumscribed_radius + r
    assert footprint_collides(RECT, pose(0, 0, yaw), world) is collides
    assert clearance(RECT, pose(0, 0, yaw), world) == pytest.approx(max(delta, 0.0), abs=1e-12)


def test_rotated_rectangle_face_vs_disc() -> None:
    yaw = 0.3
    at = pose(1.0, -2.0, yaw)
    centre = to_world(np.array([0.5 + 0.2 + 0.05, 0.1]), at)  # 5 cm beyond the front face
    world = snap(circles=(CircleObstacle((float(centre[0]), float(centre[1])), 0.2),))
    assert clearance(RECT, at, world) == pytest.approx(0.05, abs=1e-12)
    inside = snap(circles=(CircleObstacle((1.0, -2.0), 0.01),))  # a small disc inside
    assert footprint_collides(RECT, at, inside)
    assert clearance(RECT, at, inside) == 0.0


# --------------------------------------------------------------------------- polygons


def test_polygon_polygon_cases() -> None:
    origin = pose(0, 0)
    cases = [
        (box(0.6, -0.1, 1.0, 0.1), 0.1),  # 10 cm in front
        (box(0.5, -0.1, 0.9, 0.1), 0.0),  # touching the front face
        (box(-0.1, -0.1, 0.1, 0.1), 0.0),  # inside the footprint
        (box(-2.0, -2.0, 2.0, 2.0), 0.0),  # the footprint is inside it
        (box(0.7, 0.45, 1.0, 1.0), math.hypot(0.2, 0.2)),  # off the front-left corner
    ]
    for obstacle, expected in cases:
        world = snap(polygons=(obstacle,))
        assert clearance(RECT, origin, world) == pytest.approx(expected, abs=1e-12)
        assert footprint_collides(RECT, origin, world) is (expected == 0.0)


def test_crossing_polygons_without_vertices_inside() -> None:
    # a "plus": neither polygon has a vertex inside the other, the edges cross
    bar = Footprint.rectangle(2.0, 0.2)
    world = snap(polygons=(box(-0.1, -1.0, 0.1, 1.0),))
    assert footprint_collides(bar, pose(0, 0), world)
    assert clearance(bar, pose(0, 0), world) == 0.0
    assert not footprint_collides(bar, pose(0, 1.2), world)


def test_rotated_footprint_vs_polygon_and_nonconvex_obstacle() -> None:
    world = snap(polygons=(box(-0.1, 0.7, 0.1, 0.9),))
    assert clearance(RECT, pose(0, 0, math.pi / 2), world) == pytest.approx(0.2, abs=1e-12)
    # a U-shaped obstacle with the robot in its notch, 0.1 m from each side and the bottom
    u_shape = PolygonObstacle(
        np.array(
            [
                [-1.0, -1.0],
                [1.0, -1.0],
                [1.0, 1.0],
                [0.6, 1.0],
                [0.6, -0.35],
                [-0.6, -0.35],
                [-0.6, 1.0],
                [-1.0, 1.0],
            ]
        )
    )
    world = snap(polygons=(u_shape,))
    assert clearance(RECT, pose(0, 0), world) == pytest.approx(0.1, abs=1e-12)
    assert not footprint_collides(RECT, pose(0, 0), world)
    assert footprint_collides(RECT, pose(0.11, 0), world)


def test_circle_footprint_vs_polygon() -> None:
    fp = Footprint.circle(0.25)
    world = snap(polygons=(box(1.0, -1.0, 2.0, 1.0),))
    assert clearance(fp, pose(0, 0), world) == pytest.approx(0.75)
    assert clearance(fp, pose(0.75, 0), world) == 0.0
    assert footprint_collides(fp, pose(0.75, 0), world)
    assert clearance(fp, pose(1.5, 0), world) == 0.0  # centre inside
    corner = pose(0.5, 1.5)  # nearest point is the corner (1, 1)
    assert clearance(fp, corner, world) == pytest.approx(math.hypot(0.5, 0.5) - 0.25)


# --------------------------------------------------------------------------- grid


def test_grid_circle_footprint_touch_and_gap() -> None:
    world = snap(grid=grid_with([(5, 5)]))  # square [0.5, 0.6]^2
    fp = Footprint.circle(0.2)
    assert footprint_collides(fp, pose(0.3, 0.55), world)
    assert clearance(fp, pose(0.3, 0.55), world) == pytest.approx(0.0, abs=1e-12)
    assert not footprint_collides(fp, pose(0.299, 0.55), world)
    assert clearance(fp, pose(0.299, 0.55), world) == pytest.approx(0.001, abs=1e-12)
    # diagonal to the corner (0.5, 0.5)
    assert clearance(fp, pose(0.35, 0.35), world) == pytest.approx(0.15 * math.sqrt(2) - 0.2)


def test_grid_robot_centred_between_cells() -> None:
    # free cell (5, 5) between occupied (5, 4) and (5, 6): walls 5 cm either side
    world = snap(grid=grid_with([(5, 4), (5, 6)]))
    assert footprint_collides(Footprint.circle(0.05), pose(0.55, 0.55), world)
    assert not footprint_collides(Footprint.circle(0.049), pose(0.55, 0.55), world)
    assert clearance(Footprint.circle(0.049), pose(0.55, 0.55), world) == pytest.approx(0.001)
    # a robot centred on the corner shared by four cells, one of which is occupied
    corner = snap(grid=grid_with([(5, 5)]))
    assert footprint_collides(Footprint.circle(0.01), pose(0.5, 0.5), corner)
    assert clearance(Footprint.circle(0.01), pose(0.45, 0.45), corner) == pytest.approx(
        0.05 * math.sqrt(2) - 0.01
    )


@pytest.mark.parametrize("delta", [1e-3, -1e-3])
def test_grid_diamond_footprint_vertex_at_cell_face(delta: float) -> None:
    diamond = Footprint.rectangle(0.2, 0.2)  # at 45 deg a vertex points along +x
    half_diag = 0.1 * math.sqrt(2)
    world = snap(grid=grid_with([(5, 5)]))
    at = pose(0.5 - half_diag - delta, 0.55, math.pi / 4)
    assert footprint_collides(diamond, at, world) is (delta < 0)
    assert clearance(diamond, at, world) == pytest.approx(max(delta, 0.0), abs=1e-12)


def test_grid_thin_footprint_crossing_a_cell() -> None:
    # no footprint vertex in the square and no square corner in the footprint
    thin = Footprint.rectangle(1.0, 0.02)
    world = snap(grid=grid_with([(5, 5)]))
    assert footprint_collides(thin, pose(0.55, 0.55), world)
    assert clearance(thin, pose(0.55, 0.55), world) == 0.0
    assert not footprint_collides(thin, pose(0.55, 0.65), world)
    assert clearance(thin, pose(0.55, 0.65), world) == pytest.approx(0.04)


def test_grid_unknown_cells_are_free() -> None:
    data = np.zeros((20, 20), dtype=np.int16)
    data[5, 5] = -1
    world = snap(grid=OccupancyGrid(data=data, resolution=0.1))
    assert not footprint_collides(Footprint.circle(0.2), pose(0.55, 0.55), world)
    world = snap(grid=OccupancyGrid(data=data, resolution=0.1, unknown_is_occupied=True))
    assert footprint_collides(Footprint.circle(0.2), pose(0.55, 0.55), world)


def test_grid_far_cell_and_max_distance() -> None:
    data = np.zeros((400, 400), dtype=np.int16)
    data[399, 399] = 100  # square [19.95, 20.0]^2
    world = snap(grid=OccupancyGrid(data=data, resolution=0.05))
    fp = Footprint.circle(0.3)
    expected = math.hypot(9.95, 9.95) - 0.3
    assert clearance(fp, pose(10, 10), world) == pytest.approx(expected)
    assert clearance(fp, pose(10, 10), world, max_distance=1.0) == 1.0
    assert clearance(L_SHAPE, pose(10, 10, 0.4), world) == pytest.approx(
        ref_grid(L_SHAPE, pose(10, 10, 0.4), world.grid)  # type: ignore[arg-type]
    )
    empty = snap(grid=OccupancyGrid(data=np.zeros((50, 50), dtype=np.int16), resolution=0.1))
    assert clearance(fp, pose(1, 1), empty) == math.inf


def test_grid_clearance_matches_brute_force() -> None:
    rng = np.random.default_rng(11)
    for trial in range(40):
        data = np.where(rng.random((25, 25)) < 0.04, 100, 0).astype(np.int16)
        grid = OccupancyGrid(data=data, resolution=0.1, origin=(-1.25, -1.25))
        world = snap(grid=grid)
        fp = [RECT, L_SHAPE, Footprint.circle(0.2)][trial % 3]
        at = pose(*rng.uniform(-1.5, 1.5, 2), rng.uniform(-math.pi, math.pi))
        expected = ref_grid(fp, at, grid)
        assert clearance(fp, at, world) == pytest.approx(expected, abs=1e-12)
        assert footprint_collides(fp, at, world) is (expected <= CONTACT_TOLERANCE)


# --------------------------------------------------------------------------- mixed scenes


def test_clearance_hand_computed_mixed_scene() -> None:
    fp = Footprint.circle(0.5)
    grid = grid_with([(0, 0)], shape=(2, 2), origin=(-3.0, -0.05))  # square x in [-3, -2.9]
    world = snap(
        circles=(CircleObstacle((3.0, 0.0), 1.0),),  # 1.5
        polygons=(box(0.0, 1.2, 1.0, 2.0),),  # 0.7
        grid=grid,  # 2.4
    )
    assert clearance(fp, pose(0, 0), world) == pytest.approx(0.7)
    assert clearance(fp, pose(0, 0), world, max_distance=0.3) == 0.3
    assert clearance(fp, pose(-1.5, -1.0), world) == pytest.approx(
        min(math.hypot(1.4, 0.95) - 0.5, math.hypot(1.5, 2.2) - 0.5)
    )
    assert clearance(fp, pose(0, 0), snap()) == math.inf
    with pytest.raises(ValueError):
        clearance(fp, pose(0, 0), world, max_distance=-1.0)


def test_clearance_matches_brute_force_on_random_polygons() -> None:
    rng = np.random.default_rng(5)
    for trial in range(80):
        fp = [
            RECT,
            L_SHAPE,
            Footprint(polygon=random_polygon(rng, np.zeros(2), 0.5)),
            Footprint.circle(0.3),
        ][trial % 4]
        at = pose(*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi))
        obstacles = tuple(
            PolygonObstacle(random_polygon(rng, rng.uniform(-2, 2, 2), rng.uniform(0.1, 0.8)))
            for _ in range(3)
        )
        world = snap(polygons=obstacles)
        expected = min(ref_footprint_polygon(fp, at, q) for q in world.polygons)
        assert clearance(fp, at, world) == pytest.approx(expected, abs=1e-12)
        assert footprint_collides(fp, at, world) is (expected <= CONTACT_TOLERANCE)


def test_moving_obstacles_collide_where_they_are() -> None:
    walker = MovingObstacle(waypoints=np.array([[2.0, -2.0], [2.0, 2.0]]), speed=1.0, radius=0.3)
    cart = MovingObstacle(
        waypoints=np.array([[-2.0, 3.0], [-2.0, 0.0]]),
        speed=1.0,
        mode="once",
        polygon=np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]),
    )
    world = World(bounds=BOUNDS, moving=(walker, cart))
    fp = Footprint.circle(0.3)
    assert not footprint_collides(fp, pose(2.0, 0.0), world.snapshot(0.0))
    assert footprint_collides(fp, pose(2.0, 0.0), world.snapshot(2.0))
    assert not footprint_collides(fp, pose(-2.0, 0.0), world.snapshot(0.0))
    assert footprint_collides(fp, pose(-2.0, 0.0), world.snapshot(3.0))
    assert clearance(fp, pose(-2.0, -1.0), world.snapshot(5.0)) == pytest.approx(0.5)


# --------------------------------------------------------------------------- points


@pytest.mark.parametrize("fp", [Footprint.circle(0.3), RECT, L_SHAPE])
def test_points_clearance_matches_brute_force(fp: Footprint) -> None:
    rng = np.random.default_rng(3)
    points = np.vstack([rng.uniform(-3, 3, (60, 2)), rng.normal(1.0, 0.3, (300, 2))])
    poses = np.concatenate(
        [rng.uniform(-3, 3, (6, 25, 2)), rng.uniform(-math.pi, math.pi, (6, 25, 1))], axis=-1
    )
    got = points_clearance(fp, poses, points)
    assert got.shape == (6, 25)
    expected = np.empty((6, 25))
    for idx in np.ndindex(6, 25):
        body = to_body(points, poses[idx])
        if fp.radius is not None:
            d = np.linalg.norm(body, axis=1) - fp.radius
        else:
            assert fp.polygon is not None
            d = polygon_distance(body, fp.polygon)
        expected[idx] = max(float(d.min()), 0.0)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert np.any(expected == 0.0) and np.any(expected > 0.1)  # both regimes exercised


def test_points_clearance_dense_scan_like_points() -> None:
    # many points near one pose: the KD-tree rounds must go beyond the first k
    angles = np.linspace(-math.pi, math.pi, 2000, endpoint=False)
    wall = np.stack([np.full(2000, 1.0), np.linspace(-3, 3, 2000)], axis=1)
    ring = 0.9 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    points = np.vstack([wall, ring])
    got = points_clearance(RECT, pose(0.2, 0.0, 0.1), points)
    body = to_body(points, pose(0.2, 0.0, 0.1))
    assert RECT.polygon is not None
    assert float(got) == pytest.approx(max(float(polygon_distance(body, RECT.polygon).min()), 0))


def test_points_clearance_edge_cases() -> None:
    assert points_clearance(RECT, np.zeros((4, 3)), np.zeros((0, 2))).tolist() == [math.inf] * 4
    inside = points_clearance(RECT, pose(0, 0), np.array([[0.1, 0.1], [5.0, 5.0]]))
    assert inside.shape == () and float(inside) == 0.0
    one = points_clearance(RECT, pose(0, 0, math.pi / 2), np.array([[0.0, 0.8]]))
    assert float(one) == pytest.approx(0.3)
    assert float(points_clearance(Footprint.circle(0.5), pose(0, 0), np.array([[3.0, 4.0]]))) == 4.5
    with pytest.raises(ValueError):
        points_clearance(RECT, np.zeros((4, 2)), np.zeros((3, 2)))


# --------------------------------------------------------------------------- paths and bounds


def test_path_collides_and_first_collision() -> None:
    fp = Footprint.circle(0.2)
    world = snap(circles=(CircleObstacle((2.0, 0.0), 0.25),))  # contact once x >= 1.55
    path = np.stack([np.linspace(0, 3, 31), np.zeros(31), np.zeros(31)], axis=1)
    assert first_collision(fp, path, world) == 16
    assert path_collides(fp, path, world)
    assert first_collision(fp, path[:16], world) is None
    assert not path_collides(fp, path[:16], world)
    assert first_collision(fp, path[:0], world) is None


def test_swept_check_catches_thin_obstacle_between_poses() -> None:
    fp = Footprint.circle(0.1)
    world = snap(polygons=(box(1.0, -1.0, 1.02, 1.0),))
    path = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    assert not path_collides(fp, path, world)
    assert path_collides(fp, path, world, max_step=0.05)
    assert first_collision(fp, path, world, max_step=0.05) == 1
    # a bar turning on the spot sweeps through a disc at 45 degrees
    bar = Footprint.rectangle(2.0, 0.1)
    disc = snap(circles=(CircleObstacle((0.6, 0.6), 0.05),))
    turn = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi / 2]])
    assert not path_collides(bar, turn, disc)
    assert first_collision(bar, turn, disc, max_step=0.02) == 1
    # ... and the yaw interpolation takes the short way round (-pi+0.1 to pi-0.1: 0.2 rad)
    wrap = np.array([[0.0, 0.0, -math.pi + 0.1], [0.0, 0.0, math.pi - 0.1]])
    assert not path_collides(bar, wrap, disc, max_step=0.02)
    with pytest.raises(ValueError):
        path_collides(bar, turn, disc, max_step=0.0)


def test_out_of_bounds() -> None:
    bounds = (0.0, 0.0, 10.0, 5.0)
    fp = Footprint.circle(0.5)
    assert not out_of_bounds(fp, pose(0.5, 2.5), bounds)  # touching the wall is inside
    assert out_of_bounds(fp, pose(0.49, 2.5), bounds)
    assert out_of_bounds(fp, pose(5.0, 4.6), bounds)
    assert not out_of_bounds(RECT, pose(9.5, 2.5), bounds)
    assert out_of_bounds(RECT, pose(9.5, 2.5, 0.1), bounds)  # a rotated corner leaves
    assert out_of_bounds(RECT, pose(5.0, 0.2, math.pi / 2), bounds)


def test_points_clearance_polygon_with_equidistant_points() -> None:
    """Two points at the same distance from the origin: the KD-tree may list them in any
    order, and the one touching the footprint must not be skipped."""
    fp = Footprint.rectangle(0.5, 0.3)
    pts = np.array([[0.0, 0.25], [0.25, 0.0]])  # 0.1 m beside, and on the front face
    assert points_clearance(fp, np.zeros(3), pts) == 0.0
    assert points_clearance(fp, np.zeros(3), pts[::-1]) == 0.0
    # a ring of points all at 0.4 m from the origin (every one a tie for the first query)
    a = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)
    ring = 0.4 * np.column_stack([np.cos(a), np.sin(a)])
    assert fp.polygon is not None
    expected = max(float(polygon_distance(ring, fp.polygon).min()), 0.0)
    assert float(points_clearance(fp, np.zeros(3), ring)) == pytest.approx(expected, abs=1e-12)
    assert expected == pytest.approx(0.4 - math.hypot(0.25, 0.15), abs=1e-3)  # at the corners
