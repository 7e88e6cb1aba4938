"""The safety layer on random scenes: it only scales the tracker's command down (or sends
an escape), and what it lets through can stop with the margin kept (hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hinav.core.collision import points_clearance
from hinav.core.lidar import Scan
from hinav.core.models import Footprint, Robot, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.interfaces.types import StackContext
from hinav.nav.safety import SafetyAction, SafetyConfig, SafetyLayer, stopping_rollouts

FOOTPRINTS = st.sampled_from(
    [Footprint.circle(0.15), Footprint.rectangle(0.5, 0.3), Footprint.circle(0.3)]
)


def layer(footprint: Footprint) -> SafetyLayer:
    robot = Robot(model=Unicycle(), footprint=footprint)
    ctx = StackContext(
        robot=robot,
        global_path=Path(np.array([[0.0, 0.0], [5.0, 0.0]])),
        goal=np.array([5.0, 0.0]),
        control_period=0.1,
    )
    return SafetyLayer(SafetyConfig(min_neighbors=0), ctx)


@settings(max_examples=200, deadline=None, database=None)
@given(
    footprint=FOOTPRINTS,
    points=hnp.arrays(
        np.float64,
        st.tuples(st.integers(0, 30), st.just(2)),
        elements=st.floats(-1.5, 1.5, allow_nan=False),
    ),
    velocity=st.tuples(st.floats(0.0, 0.3), st.floats(-1.0, 1.0)),
    command=st.tuples(st.floats(-0.1, 0.4), st.floats(-1.5, 1.5)),
)
def test_what_passes_can_stop_with_the_margin(
    footprint: Footprint,
    points: np.ndarray,
    velocity: tuple[float, float],
    command: tuple[float, float],
) -> None:
    sl = layer(footprint)
    pose = np.zeros(3)
    d = np.hypot(points[:, 0], points[:, 1])
    pts = points[d > 1e-6]
    angles = np.arctan2(pts[:, 1], pts[:, 0])
    order = np.argsort(angles)
    scan = Scan(
        time=0.0,
        pose=pose,
        sensor_pose=pose,
        angles=angles[order],
        ranges=np.hypot(pts[:, 0], pts[:, 1])[order],
        range_max=5.0,
    )
    obs = Observation(time=0.0, pose=pose, velocity=np.array(velocity), scan=scan)
    cmd = np.array(command)
    verdict = sl.guard(obs, cmd)
    out = verdict.command
    assert np.all(np.isfinite(out))
    assert verdict.fault is None
    if verdict.action is SafetyAction.EVADE:
        return
    if verdict.action is SafetyAction.TURN:  # the command's turn alone, in place
        np.testing.assert_array_equal(out, [0.0, cmd[1]])
    else:  # a scaled-down copy of the tracker's command (the curvature kept)
        assert 0.0 <= verdict.scale <= 1.0
        expected = verdict.scale * cmd if verdict.scale > 0 else 0.0
        np.testing.assert_allclose(out, expected, atol=1e-12)
    now = float(points_clearance(sl.footprint, pose, pts)) if len(pts) else np.inf
    if verdict.reason == "unavoidable":  # nothing keeps the margin: the best it has
        return
    if now >= sl.margin:  # it was outside the margin: the command sent stops outside it
        poses = stopping_rollouts(
            sl.model, pose, np.array(velocity), out[None], hold=sl.hold, step=sl.step,
            steps=sl.steps,
        )  # fmt: skip
        clear = points_clearance(sl.footprint, poses, pts) if len(pts) else np.array([np.inf])
        assert float(np.min(clear)) >= sl.margin - 1e-9
