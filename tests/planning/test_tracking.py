"""The moving-obstacle tracker: velocity fitting and merged clusters."""

from __future__ import annotations

import numpy as np

from hinav.planning.tracking import (
    MovingObstacleTracker,
    TrackingConfig,
    cluster,
    pair_clusters,
    small_clusters,
)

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


def test_two_legs_seen_apart_are_one_cluster_but_lone_returns_are_not_joined() -> None:
    a = np.linspace(2.0, 4.3, 3)
    leg = 0.06 * np.column_stack([np.cos(a), np.sin(a)])
    left, right = leg + np.array([3.0, 0.15]), leg + np.array([3.0, -0.15])
    wall = np.column_stack([np.full(5, 5.0), np.linspace(-0.06, 0.06, 5)])  # seen between them
    grazing = np.column_stack([np.linspace(1.0, 2.2, 4), np.full(4, 2.0)])  # 0.4 m apart
    far = leg + np.array([3.0, 2.0])
    points = np.vstack([right, wall, left, grazing, far])
    labels = cluster(points, 0.25, wrap=False)
    assert len(np.unique(labels)) == 1 + 1 + 1 + 4 + 1  # legs apart, returns 0.4 m apart
    joined = pair_clusters(points, labels, 0.45, 1.0)
    assert joined[0] == joined[8] and len(np.unique(joined[:3])) == 1  # right leg + left leg
    assert joined[3] != joined[0]  # the wall behind is 2 m away
    assert len(np.unique(joined[11:15])) == 4  # one return each: never joined
    assert joined[-1] != joined[0]
    clusters = small_clusters(points, joined, 3, 1.0)
    assert [len(c) for c in clusters] == [6, 5, 3]  # the person, the wall, the far leg
    np.testing.assert_array_equal(pair_clusters(points, labels, 0.0, 1.0), labels)
    # two legs whose union is larger than max_size stay apart
    np.testing.assert_array_equal(pair_clusters(points, labels, 0.45, 0.2)[:8], labels[:8])


def _scan(legs: list[np.ndarray], radius: float, wall_x: float) -> np.ndarray:
    """A 1-degree lidar at the origin looking at leg discs (centres [m], ``radius`` [m])
    in front of a wall at ``x = wall_x`` [m]: the nearest hit per beam, in beam order."""
    angles = np.deg2rad(np.arange(-80.0, 10.0, 1.0))
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    hit = wall_x / d[:, 0]
    for c in legs:
        along = d @ c
        miss = along**2 - (c @ c - radius**2)
        t = np.where(miss >= 0.0, along - np.sqrt(np.maximum(miss, 0.0)), np.inf)
        hit = np.minimum(hit, np.where(t > 0.0, t, np.inf))
    return d * hit[:, None]


def _legs_walk(pair_distance: float) -> tuple[set[int], float | None]:
    """A person walking across the robot's line (at x = 3 m, 1 m/s towards +y) seen as
    two legs 0.3 m apart that swing 0.15 m ahead and behind (the simulator's gait), the
    wall behind seen between them: the idents of the tracks that counted as movers, and
    when the first did [s]."""
    tracker = MovingObstacleTracker(TrackingConfig(pair_distance=pair_distance))
    idents: set[int] = set()
    first = None
    for k in range(40):
        t = k * PERIOD
        body = np.array([3.0, -3.0 + 1.0 * t])
        swing = 0.15 * np.sin(np.pi * t / 0.7)  # [m] fore/aft: a 0.7 m step at 1 m/s
        legs = [body + np.array([-0.15, swing]), body + np.array([0.15, -swing])]
        for track in tracker.update(_scan(legs, 0.06, 5.0), t):
            idents.add(track.ident)
            first = t if first is None else first
    return idents, first


def test_a_person_seen_as_two_legs_is_one_mover() -> None:
    # at 3 m a 1-degree lidar sees each leg with one or two beams: apart, neither is a
    # cluster worth tracking; joined, they are one track that moves
    idents, first = _legs_walk(0.45)
    assert len(idents) == 1
    assert first is not None and first <= 1.5
    assert _legs_walk(0.0) == (set(), None)
