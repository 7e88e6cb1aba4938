"""The moving-obstacle tracker: velocity fitting and merged clusters."""

from __future__ import annotations

import numpy as np

from hinav.planning.tracking import MovingObstacleTracker, TrackingConfig

PERIOD = 0.1  # [s] scan period


def _arc(centre: np.ndarray, radius: float = 0.25) -> np.ndarray:
    """The half of a disc seen from the origin, in beam order (by angle) [m]."""
    facing = np.arctan2(-centre[1], -centre[0])
    a = facing + np.linspace(-np.pi / 2, np.pi / 2, 15)
    pts = centre + radius * np.column_stack([np.cos(a), np.sin(a)])
    return pts[np.argsort(np.arctan2(pts[:, 1], pts[:, 0]))]


def _walk(
    config: TrackingConfig, scans: int, *, box_from: int | None = None, box_points: int = 6
) -> list[np.ndarray]:
    """A person walking at (-0.35, 0.1) m/s seen by a noisily localised robot (each scan
    shifted by 1.2 cm of noise, as a pose error does); the tracked velocities per scan."""
    rng = np.random.default_rng(7)
    tracker = MovingObstacleTracker(config)
    start, velocity = np.array([3.0, -0.5]), np.array([-0.35, 0.1])
    out = []
    for k in range(scans):
        pts = _arc(start + velocity * k * PERIOD)
        if box_from is not None and k >= box_from:  # a box right beside the person
            step = 0.3 / box_points * np.arange(box_points)[:, None] * [1, 0]
            box = pts.mean(axis=0) + np.array([0.0, 0.3]) + step
            pts = np.vstack([pts, box])
            pts = pts[np.argsort(np.arctan2(pts[:, 1], pts[:, 0]))]
        tracker.update(pts + rng.normal(0.0, 0.012, size=2), k * PERIOD)
        moving = tracker.moving()
        out.append(moving[0].velocity.copy() if moving else np.full(2, np.nan))
    return out


def test_the_velocity_is_fitted_over_the_window_not_scan_to_scan() -> None:
    truth = np.array([-0.35, 0.1])
    fitted = np.array(_walk(TrackingConfig(), 40)[20:])
    smoothed = np.array(_walk(TrackingConfig(velocity_window=0.0), 40)[20:])
    err_fit = np.linalg.norm(fitted - truth, axis=1)
    err_smooth = np.linalg.norm(smoothed - truth, axis=1)
    assert np.all(np.isfinite(err_fit)) and err_fit.max() < 0.06
    assert err_fit.mean() < 0.5 * err_smooth.mean()


def test_a_centroid_jump_from_a_merged_cluster_leaves_the_velocity() -> None:
    """A box appearing beside the person merges with them into one cluster: the centroid
    jumps 10 cm in one scan (1 m/s) without anyone moving that fast."""
    truth = np.array([-0.35, 0.1])
    config = TrackingConfig(max_speed=0.8)
    v = np.array(_walk(config, 30, box_from=20))
    assert np.linalg.norm(v[20] - truth) < 0.1  # the jump is not a measurement
    ungated = np.array(_walk(TrackingConfig(max_speed=100.0), 30, box_from=20))
    assert np.linalg.norm(ungated[20] - truth) > np.linalg.norm(v[20] - truth)


def test_a_person_lost_for_a_moment_is_predicted_to_walk_on() -> None:
    """A dropped scan or an occlusion: the track coasts on its velocity for ``coast``
    seconds, then it is kept where it was last seen, standing (for ``memory`` seconds)."""
    tracker = MovingObstacleTracker(TrackingConfig())
    start, velocity = np.array([3.0, -0.5]), np.array([-0.35, 0.1])
    for k in range(20):
        tracker.update(_arc(start + velocity * k * PERIOD), k * PERIOD)
    wall = np.column_stack([np.full(40, 6.0), np.linspace(-2.0, 2.0, 40)])  # far, static
    for k in range(20, 26):  # 0.6 s without the person
        tracker.update(wall, k * PERIOD)
    (lost,) = tracker.moving()
    np.testing.assert_allclose(lost.velocity, velocity, atol=0.05)
    predicted = tracker.predicted_points()
    ahead = lost.points + velocity * 0.6  # where the person is now
    assert np.min(np.linalg.norm(predicted[:, None] - ahead.mean(axis=0), axis=2)) < 0.3
    for k in range(26, 36):  # 1.6 s in all: it no longer walks on
        tracker.update(wall, k * PERIOD)
    (kept,) = tracker.moving()
    np.testing.assert_array_equal(kept.velocity, [0.0, 0.0])


def test_a_cluster_that_doubles_in_one_scan_is_a_merge_not_a_measurement() -> None:
    """A large box joining the person's cluster: the centroid shifts by less than
    ``max_speed`` allows, but the point count nearly doubles; the velocity is kept."""
    truth = np.array([-0.35, 0.1])
    v = np.array(_walk(TrackingConfig(), 30, box_from=20, box_points=12))
    assert np.linalg.norm(v[20] - truth) < 0.1
    assert np.all(np.linalg.norm(v[20:] - truth, axis=1) < 0.15)


def _random_scan(rng: np.random.Generator) -> np.ndarray:
    """A full-circle scan in beam order: walls at random ranges with gaps and small
    objects (random clusters of every size) [m]."""
    n = int(rng.integers(0, 400))
    angles = np.sort(rng.uniform(-np.pi, np.pi, n))
    ranges = np.repeat(rng.uniform(0.5, 8.0, 12), -(-n // 12))[:n]
    ranges = ranges + rng.normal(0.0, 0.05, n) * rng.integers(0, 2, n)
    return np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])


def test_small_clusters_equal_the_per_label_loop_they_replaced() -> None:
    from hinav.planning.tracking import cluster, small_clusters

    rng = np.random.default_rng(3)
    for _ in range(300):
        pts = _random_scan(rng)
        labels = cluster(pts, 0.25)
        got = small_clusters(pts, labels, 3, 1.0)
        expected = []
        for lab in np.unique(labels):
            member = pts[labels == lab]
            extent = np.ptp(member, axis=0)
            if len(member) >= 3 and float(np.hypot(*extent)) <= 1.0:
                expected.append(member)
        assert len(got) == len(expected)
        for g, e in zip(got, expected, strict=True):
            assert np.array_equal(g, e)


def test_the_thinned_trail_equals_the_norm_loop_it_replaced() -> None:
    from hinav.planning.tracking import _spaced

    rng = np.random.default_rng(4)
    for _ in range(300):
        past = np.cumsum(rng.normal(0.0, 0.06, size=(int(rng.integers(1, 80)), 2)), axis=0)
        keep = [0]
        for i in range(1, len(past)):
            if np.linalg.norm(past[i] - past[keep[-1]]) >= 0.1:
                keep.append(i)
        assert _spaced(past, 0.1) == keep
