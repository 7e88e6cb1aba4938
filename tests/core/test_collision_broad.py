"""The broad phase of ``footprint_collides`` never changes its answer."""

from __future__ import annotations

import numpy as np

from hinav.core.collision import _as_poses, _collisions, footprint_collides
from hinav.core.models import Footprint
from hinav.core.world import MovingObstacle, PolygonObstacle, World


def test_broad_phase_keeps_every_answer() -> None:
    rng = np.random.default_rng(0)
    boxes = []
    for _ in range(12):
        cx, cy = rng.uniform(0.0, 10.0, 2)
        w, h = rng.uniform(0.2, 2.0, 2)
        boxes.append(
            PolygonObstacle(np.array([[cx, cy], [cx + w, cy], [cx + w, cy + h], [cx, cy + h]]))
        )
    mover = MovingObstacle(
        waypoints=np.array([[1.0, 1.0], [8.0, 8.0]]),
        speed=0.5,
        polygon=np.array([[0.0, 0.0], [0.4, 0.0], [0.4, 0.4], [0.0, 0.4]]),
    )
    hits = 0
    for world in (
        World(bounds=(0, 0, 10, 10), polygons=tuple(boxes)),
        World(bounds=(0, 0, 10, 10), polygons=tuple(boxes), moving=(mover,)),
    ):
        for fp in (Footprint.rectangle(0.6, 0.4), Footprint.circle(0.25)):
            for t in np.linspace(0.0, 20.0, 9):
                snap = world.snapshot(float(t))
                for pose in np.column_stack(
                    [rng.uniform(-1.0, 11.0, (60, 2)), rng.uniform(-np.pi, np.pi, 60)]
                ):
                    full = bool(_collisions(fp, _as_poses(pose), snap)[0])
                    assert footprint_collides(fp, pose, snap) == full
                    hits += full
    assert hits > 50  # both answers occur
