"""The tangential join of a local path onto the global path (``replan.join``)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from hinav.core.path import Path
from hinav.planning.perception import ObstacleView
from hinav.planning.replan import join


def _layer(join_length: float = 0.6) -> SimpleNamespace:
    path = Path(np.column_stack([np.linspace(0.0, 5.0, 101), np.zeros(101)]))
    return SimpleNamespace(
        global_path=path,
        config=SimpleNamespace(join_length=join_length),
        offsets=np.zeros((1, 2)),
        radius=0.15,
        margin=0.1,
    )


def _turns(points: np.ndarray) -> np.ndarray:
    h = np.unwrap(np.arctan2(np.diff(points[:, 1]), np.diff(points[:, 0])))
    return np.abs(np.diff(h))


def test_the_join_is_tangential_at_both_ends() -> None:
    """The DWA stopped 0.12 m beside the sub-goal heading 0.8 rad off the path (as on
    `aisle`, where the old join stepped sideways at 1.5 rad): the join leaves along the
    robot's heading and arrives along the path's, without a kink."""
    layer = _layer()
    end = np.array([1.0, -0.12, 0.8])
    pts = join(layer, end, 1.0, ObstacleView(points=np.zeros((0, 2))))
    full = np.vstack([end[None, :2], pts])
    np.testing.assert_allclose(full[-1], [1.6, 0.0], atol=1e-9)
    first = np.arctan2(*(full[1] - full[0])[::-1])
    last = np.arctan2(*(full[-1] - full[-2])[::-1])
    assert abs(first - 0.8) < 0.15 and abs(last) < 0.05
    assert np.max(_turns(full)) < 0.3  # per 5 cm: no kink
    old = np.vstack([end[None, :2], layer.global_path.slice(1.0, 1.6, spacing=0.05).points])
    assert np.max(_turns(old)) > 1.0  # what it replaces


def test_a_blocked_curve_falls_back_to_the_global_paths_stretch() -> None:
    layer = _layer()
    end = np.array([1.0, -0.12, 0.8])
    free = join(layer, end, 1.0, ObstacleView(points=np.zeros((0, 2))))
    mid = free[len(free) // 2]
    # an obstacle 0.2 m below the curve's middle: nearer to it than to the global path
    obstacle = mid + np.array([0.0, -0.2])
    view = ObstacleView(points=np.array([obstacle]))
    pts = join(layer, end, 1.0, view)
    straight = layer.global_path.slice(1.0, 1.6, spacing=0.05).points[1:]
    own = np.min(np.linalg.norm(straight - obstacle, axis=1))
    curve = np.min(np.linalg.norm(free - obstacle, axis=1))
    assert curve < own  # the curve is the nearer of the two
    np.testing.assert_array_equal(pts, straight)


def test_a_robot_on_the_sub_goal_joins_straight_on() -> None:
    layer = _layer()
    pts = join(layer, np.array([1.0, 0.0, 0.0]), 1.0, ObstacleView(points=np.zeros((0, 2))))
    assert np.max(np.abs(pts[:, 1])) < 1e-9
    np.testing.assert_allclose(pts[-1], [1.6, 0.0], atol=1e-9)
