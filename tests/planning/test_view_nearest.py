"""ObstacleView.nearest: the compiled exhaustive search against the KD-tree."""

from __future__ import annotations

import numpy as np

from hinav.planning import backend
from hinav.planning.perception import ObstacleView


def test_the_view_answers_the_same_with_and_without_the_kernels() -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        view = ObstacleView(points=rng.uniform(-5.0, 5.0, (int(rng.integers(0, 400)), 2)))
        q = rng.uniform(-6.0, 6.0, (3, int(rng.integers(1, 30)), 2))
        with backend.use_compiled(True):
            d_c, near_c = view.nearest(q)
        with backend.use_compiled(False):
            d_np, near_np = view.nearest(q)
        assert d_c.shape == q.shape[:-1] and near_c.shape == q.shape
        assert np.array_equal(d_c, d_np)
        assert np.array_equal(near_c, near_np, equal_nan=True)
