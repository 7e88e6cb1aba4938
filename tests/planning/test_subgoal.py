"""Sub-goal selection (SPEC section 2, eqs. 12-18)."""

from __future__ import annotations

import numpy as np
import pytest

from hinav.core.path import Path
from hinav.planning.perception import ObstacleView
from hinav.planning.subgoal import (
    AdaptiveSubgoal,
    AdaptiveSubgoalConfig,
    FixedSubgoal,
    SubgoalQuery,
    candidate_costs,
    subpath_index,
)

STRAIGHT = Path(np.array([[0.0, 0.0], [20.0, 0.0]])).resample(0.05)


def disc_points(center: tuple[float, float], radius: float, n: int = 60) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.array(center) + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def query(
    points: np.ndarray, s_robot: float, blocked: tuple[float, float], **kw: object
) -> SubgoalQuery:
    pos = STRAIGHT.point_at(s_robot)
    base: dict[str, object] = dict(
        path=STRAIGHT,
        s_robot=s_robot,
        position=pos,
        obstacle=points[np.argmin(np.linalg.norm(points - pos, axis=1))],
        s_blocked=blocked,
        view=ObstacleView(points=points),
        free_distance=0.25,
        offsets=np.zeros((1, 2)),
        radius=0.15,
        margin=0.1,
        tail=0.6,
    )
    base.update(kw)
    return SubgoalQuery(**base)  # type: ignore[arg-type]


def test_subpath_index() -> None:
    assert subpath_index(0.0, 2.0) == (0, 0.0)
    j, d = subpath_index(5.3, 2.0)
    assert j == 2 and d == pytest.approx(1.3)


def test_fixed_is_delta_s_ahead() -> None:
    pts = disc_points((3.0, 0.0), 0.2)
    choice = FixedSubgoal().select(query(pts, 1.0, (2.5, 3.5)))
    np.testing.assert_allclose(choice.best, [3.0, 0.0])  # even though it is on the obstacle


def test_gamma_switches_at_tau_path() -> None:
    sel = AdaptiveSubgoal(
        AdaptiveSubgoalConfig(subpath_length=2.0, switch_distance=1.0, radius=3.0)
    )
    pts = disc_points((2.3, 0.0), 0.2)
    early = query(pts, 0.5, (1.85, 2.75))  # d_curr = 0.5 < tau_path: rest of the current one
    s, rule = sel.viable_region(early)
    assert rule == "current_subpath"
    assert len(s) == 0  # the current sub-path ends before the obstacle does
    pts_near = disc_points((1.0, 0.0), 0.2)
    s, rule = sel.viable_region(query(pts_near, 0.2, (0.55, 1.45)))
    assert rule == "current_subpath"
    assert len(s) and s.min() > 1.45 and s.max() <= 2.0 + 1e-9
    late = query(pts, 1.2, (1.85, 2.75))  # d_curr = 1.2 >= tau_path: the next sub-path
    s, rule = sel.viable_region(late)
    assert rule == "next_subpath"
    assert s.min() >= 2.75 and s.max() <= 4.0 + 1e-9


def test_candidate_next_to_an_obstacle_is_not_chosen() -> None:
    sel = AdaptiveSubgoal(AdaptiveSubgoalConfig(radius=3.0))
    # the obstacle on the path, and a second one sitting just beside the path further on
    pts = np.vstack([disc_points((2.5, 0.0), 0.2), disc_points((3.6, 0.35), 0.1)])
    choice = sel.select(query(pts, 1.2, (2.05, 2.95)))
    best = choice.best
    assert best is not None
    d = np.min(np.linalg.norm(pts - best, axis=1))
    assert d > sel.config.obstacle_threshold
    assert choice.costs["ob"][0] < sel.config.obstacle_max


def test_yaw_cost_prefers_a_candidate_aligned_with_the_path() -> None:
    cfg = AdaptiveSubgoalConfig()
    position = np.array([0.0, 0.0])
    pts = np.array([[2.0, 0.0], [0.0, 2.0]])  # both 2 m away and equally clear
    tangents = np.array([0.0, 0.0])  # the path runs along +x at both
    c = candidate_costs(pts, tangents, position, np.array([1.0, 1.0]), cfg)
    assert c["yaw"][0] == pytest.approx(0.0)
    assert c["yaw"][1] == pytest.approx(1.0)
    assert c["total"][0] < c["total"][1]
    assert c["dist"][0] == c["dist"][1]


def test_ob_cost_is_eq_15() -> None:
    cfg = AdaptiveSubgoalConfig(obstacle_threshold=0.35, obstacle_max=10.0)
    c = candidate_costs(
        np.array([[1.0, 0.0], [2.0, 0.0]]), np.zeros(2), np.zeros(2), np.array([0.3, 0.5]), cfg
    )
    np.testing.assert_allclose(c["ob"], [10.0, 2.0])


def test_deferred_while_far_then_beyond_obstacle() -> None:
    sel = AdaptiveSubgoal(AdaptiveSubgoalConfig(radius=2.0, defer_distance=1.2))
    wall = np.vstack([disc_points((4.0, 0.0), 0.2)])
    far = sel.select(query(wall, 0.0, (3.55, 4.45)))
    assert far.rule == "deferred" and far.best is None
    near = sel.select(query(wall, 2.5, (3.55, 4.45)))
    assert near.best is not None
    assert near.s[0] > 4.45


def test_the_rule_is_an_enum_with_a_backups_flag_and_the_old_label() -> None:
    from hinav.interfaces.planning import SubgoalRule

    sel = AdaptiveSubgoal(AdaptiveSubgoalConfig(radius=2.0))
    post = disc_points((3.0, 0.0), 0.2)
    choice = sel.select(query(post, 2.1, (2.55, 3.45)))  # 0.1 m into the sub-path [2, 4]
    assert choice.rule is SubgoalRule.CURRENT_SUBPATH and choice.backups
    assert choice.label == "current_subpath+backups" == choice.trace()["rule"]
    assert type(choice.label) is str and not choice.deferred
    assert choice.s.max() > 4.0  # the backups: the next sub-path beyond the obstacle
    far = sel.select(query(disc_points((4.0, 0.0), 0.2), 0.0, (3.55, 4.45)))
    assert far.rule is SubgoalRule.DEFERRED and far.deferred and not far.backups
    assert far.label == "deferred"
    fixed = FixedSubgoal().select(query(post, 1.0, (2.55, 3.45)))
    assert fixed.rule is SubgoalRule.FIXED and fixed.label == "fixed" and not fixed.backups
