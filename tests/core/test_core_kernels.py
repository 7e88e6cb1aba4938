"""The core layer's compiled kernels against the numpy (and scipy) code they replace."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from hinav.core.collision import clearance, footprint_collides
from hinav.core.compiled import core_kernels
from hinav.core.models import Footprint
from hinav.core.world import CircleObstacle, PolygonObstacle, World
from hinav.planning import backend

kernels = core_kernels()
needs_kernels = pytest.mark.skipif(kernels is None, reason="numba is not installed")


@needs_kernels
def test_exhaustive_nearest_points_equal_the_kd_tree_to_the_last_bit() -> None:
    assert kernels is not None
    rng = np.random.default_rng(1)
    for _ in range(200):
        pts = rng.uniform(-10.0, 10.0, (int(rng.integers(1, 900)), 2))
        q = rng.uniform(-12.0, 12.0, (int(rng.integers(1, 80)), 2))
        d, i = kernels.nearest_points(q, pts)
        d_tree, i_tree = cKDTree(pts).query(q)
        assert np.array_equal(d, d_tree)
        assert np.array_equal(pts[i], pts[i_tree])


def _random_world(rng: np.random.Generator) -> World:
    circles = tuple(
        CircleObstacle((float(x), float(y)), float(r))
        for x, y, r in zip(
            *rng.uniform(-3.0, 3.0, (2, int(rng.integers(0, 4)))),
            rng.uniform(0.05, 0.6, 4),
            strict=False,
        )
    )
    polygons = []
    for _ in range(int(rng.integers(0, 5))):
        c = rng.uniform(-3.0, 3.0, 2)
        a = np.sort(rng.uniform(0.0, 2.0 * np.pi, int(rng.integers(3, 7))))
        r = rng.uniform(0.2, 1.0, len(a))
        polygons.append(PolygonObstacle(c + np.column_stack([r * np.cos(a), r * np.sin(a)])))
    return World(bounds=(-5.0, -5.0, 5.0, 5.0), circles=circles, polygons=tuple(polygons))


def test_disc_contacts_and_clearances_equal_the_numpy_code() -> None:
    rng = np.random.default_rng(6)
    contacts = 0
    for _ in range(300):
        snap = _random_world(rng).snapshot(0.0)
        fp = Footprint.circle(float(rng.uniform(0.05, 0.4)))
        for pose in rng.uniform(-3.5, 3.5, (10, 3)):
            with backend.use_compiled(True):
                hit, d = footprint_collides(fp, pose, snap), clearance(fp, pose, snap)
                d_cap = clearance(fp, pose, snap, max_distance=0.3)
            with backend.use_compiled(False):
                assert hit == footprint_collides(fp, pose, snap)
                assert d == clearance(fp, pose, snap)
                assert d_cap == clearance(fp, pose, snap, max_distance=0.3)
            contacts += hit
    assert 100 < contacts < 2900  # both answers are exercised


def test_lidar_ranges_equal_the_numpy_code_to_the_last_bit() -> None:
    from hinav.core.lidar import Lidar, LidarConfig

    rng = np.random.default_rng(8)
    lidar = Lidar(LidarConfig(beams=90, range=4.0))
    inside = 0
    for _ in range(150):
        snap = _random_world(rng).snapshot(0.0)
        for pose in rng.uniform(-3.5, 3.5, (5, 3)):
            with backend.use_compiled(True):
                got = lidar.cast(snap, pose)
            with backend.use_compiled(False):
                expected = lidar.cast(snap, pose)
            assert np.array_equal(got, expected)
            inside += bool(np.all(got == 0.0))
    assert inside > 0  # the inside-a-polygon answer is exercised
