"""The grid-planned detour where the DWA finds no local path (``hinav.planning.detour``)."""

from __future__ import annotations

import numpy as np
from tests.planning.test_layer import layer

from hinav.planning.detour import detour_path
from hinav.planning.perception import ObstacleView
from hinav.planning.risk import path_clearance


def _cup() -> np.ndarray:
    """A U of points open towards the robot (x < 2), across the global path y = 0: the
    way on lies around it, not through it."""
    back = np.column_stack([np.full(41, 2.6), np.linspace(-1.0, 1.0, 41)])
    sides = [np.column_stack([np.linspace(1.6, 2.6, 21), np.full(21, y)]) for y in (-1.0, 1.0)]
    return np.vstack([back, *sides])


def test_the_detour_goes_round_the_pocket_and_keeps_the_margin() -> None:
    p = layer()
    view = ObstacleView(points=_cup())
    found = detour_path(p, np.array([1.9, 0.0]), view, 2.6)
    assert found is not None
    path, goal = found
    np.testing.assert_allclose(path.points[0], [1.9, 0.0])
    np.testing.assert_allclose(path.points[-1], goal)
    assert goal[0] > 2.6 and abs(goal[1]) < 1e-9  # back on the global path, past the cup
    assert np.max(np.abs(path.points[:, 1])) > 1.0  # round the side of the cup
    s = np.arange(0.3, path.length, 0.05)
    clear, _ = path_clearance(path, s, view, p.offsets, p.radius)
    assert float(np.min(clear)) >= 0.5 * p.margin


def test_no_detour_when_the_way_is_walled_off() -> None:
    p = layer()
    wall = np.column_stack([np.full(201, 2.6), np.linspace(-5.0, 5.0, 201)])
    assert detour_path(p, np.array([1.9, 0.0]), ObstacleView(points=wall), 2.6) is None


def _replans(detour_after: int) -> list[tuple[str, str | None]]:
    from tests.planning.test_layer import obs

    p = layer(detour_after=detour_after, via_points=False)
    pose = np.array([1.9, 0.0, 0.0])
    pts = _cup()
    seen: list[tuple[str, str | None]] = []
    for k in range(40):
        o = obs(pose, pts, 0.1 * k)
        o = type(o)(time=o.time, pose=o.pose, velocity=np.zeros(2), scan=o.scan)
        out = p.plan(o, trace=True)
        assert out.trace is not None
        seen.append((str(out.trace["transition"]), out.trace.get("replan", {}).get("status")))
        if out.reference.kind == "local":
            assert np.max(np.abs(out.reference.path.points[:, 1])) > 1.0  # round the cup
            break
    return seen


def test_the_layer_takes_a_detour_after_failed_replans() -> None:
    """A robot at rest in the cup: every DWA local path fails (the replans retry for
    ever); with a detour allowed after one failure, the first replan hands on a
    grid-planned local path round the cup."""
    never = _replans(100)
    assert len(never) == 40 and ("replan_failed", "failed") in never
    assert all(t != "local_path" for t, _ in never)
    assert _replans(1)[-1] == ("local_path", "detour")
