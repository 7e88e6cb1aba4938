"""The planning layer's modes (Algorithm 1): entering avoidance, hysteresis, returning."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hinav.core.lidar import Scan
from hinav.core.models import Footprint, Robot, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.interfaces.registry import PLANNERS
from hinav.interfaces.types import Mode, StackContext
from hinav.planning.recoveries import backoff_path
from hinav.scenario.stack import load_components

load_components()
PATH = Path(np.array([[0.0, 0.0], [20.0, 0.0]])).resample(0.05)
ROBOT = Robot(model=Unicycle(), footprint=Footprint.circle(0.15), safety_margin=0.1)


def scan_of(points: np.ndarray, pose: np.ndarray, t: float) -> Scan:
    """A 360-beam scan seeing the given world points from ``pose``."""
    rel = points - pose[:2]
    ang = np.arctan2(rel[:, 1], rel[:, 0]) - pose[2]
    ang = (ang + np.pi) % (2 * np.pi) - np.pi
    beams = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    ranges = np.full(360, np.inf)
    idx = np.round((ang + np.pi) / (2 * np.pi / 360)).astype(int) % 360
    np.minimum.at(ranges, idx, np.linalg.norm(rel, axis=1))
    return Scan.from_arrays(ranges, beams, pose=pose, range_max=5.0, time=t)


def disc(center: tuple[float, float], radius: float) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    return np.array(center) + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def layer(**params: object):  # type: ignore[no-untyped-def]
    ctx = StackContext(
        robot=ROBOT, global_path=PATH, goal=np.array([20.0, 0.0]), control_period=0.1
    )
    planner = PLANNERS.get("improved-dwa")({"track_moving": False, **params}, ctx)
    planner.reset(PATH)
    return planner


def obs(pose: np.ndarray, points: np.ndarray, t: float) -> Observation:
    return Observation(
        time=t, pose=pose, velocity=np.array([0.3, 0.0]), scan=scan_of(points, pose, t)
    )


def test_clear_path_stays_nominal() -> None:
    p = layer()
    far = disc((3.0, 1.2), 0.2)  # beside the path, clear of the footprint + margin
    for k in range(10):
        out = p.plan(obs(np.array([0.1 * k, 0.0, 0.0]), far, 0.1 * k))
        assert out.mode is Mode.NOMINAL and out.reference.kind == "global"


def test_blocked_path_enters_avoidance_with_a_new_reference() -> None:
    p = layer()
    box = disc((1.5, 0.0), 0.2)
    out = p.plan(obs(np.array([0.0, 0.0, 0.0]), box, 0.0))
    assert out.mode is Mode.AVOIDANCE
    assert out.reference.kind == "local" and out.reference.version == 1
    lp = out.reference.path
    np.testing.assert_allclose(lp.start, [0.0, 0.0])
    # the local path keeps the footprint plus margin off the obstacle
    d = np.min(np.linalg.norm(lp.points[:, None] - box[None], axis=2), axis=1)
    assert d.min() > 0.15 + 0.1
    # it ends back on the global path, beyond the obstacle
    assert abs(lp.end[1]) < 1e-6 and lp.end[0] > 1.7


def test_hysteresis_and_return_to_nominal() -> None:
    p = layer(min_avoid_time=1.0, exit_margin=0.05)
    box = disc((1.5, 0.0), 0.2)
    out = p.plan(obs(np.array([0.0, 0.0, 0.0]), box, 0.0))
    assert out.mode is Mode.AVOIDANCE
    # the obstacle is gone but the robot is far off the global path: stay in avoidance
    assert p.plan(obs(np.array([1.0, 0.5, 0.0]), np.zeros((0, 2)), 1.5)).mode is Mode.AVOIDANCE
    # back on the path, but the dwell time has not passed (just switched): hold on
    p2 = layer(min_avoid_time=5.0)
    p2.plan(obs(np.array([0.0, 0.0, 0.0]), box, 0.0))
    assert p2.plan(obs(np.array([0.5, 0.0, 0.0]), np.zeros((0, 2)), 1.0)).mode is Mode.AVOIDANCE
    # on the path, the way clear with the wider exit margin, dwell passed: nominal again
    back = p.plan(obs(np.array([3.0, 0.0, 0.0]), np.zeros((0, 2)), 3.0))
    assert back.mode is Mode.NOMINAL and back.reference.kind == "global"
    assert back.reference.version > out.reference.version
    # an obstacle whose clearance lies between the enter and the exit thresholds does
    # not switch a nominal robot into avoidance (no chatter) ...
    side = disc((5.0, 0.15 + 0.2 + 0.12), 0.2)  # path clearance 0.12 m: > 0.10, < 0.15
    assert p.plan(obs(np.array([3.1, 0.0, 0.0]), side, 3.1)).mode is Mode.NOMINAL
    # ... but keeps a robot in avoidance from returning while its local path lasts
    p3 = layer(min_avoid_time=0.0, join_length=1.5)
    first = p3.plan(obs(np.array([0.0, 0.0, 0.0]), box, 0.0))
    lp = first.reference.path
    on_tail = lp.point_at(lp.length - 0.8)  # on the join back to the global path, 0.8 m left
    assert abs(on_tail[1]) < 0.15  # the tangential join: nearly back on the global path
    side_ahead = disc((on_tail[0] + 1.5, 0.15 + 0.2 + 0.12), 0.2)
    held = p3.plan(obs(np.array([on_tail[0], 0.0, 0.0]), side_ahead, 3.0))
    assert held.mode is Mode.AVOIDANCE
    # with the wider band clear, the same robot returns
    freed = p3.plan(obs(np.array([on_tail[0], 0.0, 0.0]), np.zeros((0, 2)), 3.1))
    assert freed.mode is Mode.NOMINAL


def test_replans_only_when_needed() -> None:
    p = layer()
    box = disc((1.5, 0.0), 0.2)
    first = p.plan(obs(np.array([0.0, 0.0, 0.0]), box, 0.0))
    v0 = first.reference.version
    # following its own local path, with the same obstacle: the same reference
    for k in range(1, 6):
        pose = np.append(first.reference.path.point_at(0.03 * k), 0.0)
        out = p.plan(obs(pose, box, 0.1 * k))
        assert out.reference.version == v0
    assert p.memory.replans == 1


@pytest.mark.parametrize("name", ["dwa", "improved-dwa"])
def test_both_planners_build_with_their_rules(name: str) -> None:
    ctx = StackContext(
        robot=ROBOT, global_path=PATH, goal=np.array([20.0, 0.0]), control_period=0.1
    )
    planner = PLANNERS.get(name)({}, ctx)
    assert planner.selector.name == ("fixed" if name == "dwa" else "adaptive")
    critics = {c.name for c, _ in planner.dwa.critics}
    assert ("heading" in critics) == (name == "dwa")
    assert ("curvature" in critics) == (name == "improved-dwa")


def test_backoff_from_inside_the_margin_leads_away_from_the_obstacle() -> None:
    """Inside the margin (here 0.04 m from a box corner, facing past it) the generator may
    find no local path; the layer then backs off along a short straight path on which the
    clearance only grows, and replans from outside the margin."""
    p = layer()
    box = np.array([[x, y] for x in np.linspace(0.6, 1.1, 26) for y in (-0.15, 0.35)])
    box = np.vstack([box, [[x, y] for x in (0.6, 1.1) for y in np.linspace(-0.15, 0.35, 26)]])
    pose = np.array([0.44, -0.25, -0.48])  # corner (0.6, -0.15) at 0.189 m: clearance 0.039
    o = Observation(time=0.0, pose=pose, velocity=np.zeros(2), scan=scan_of(box, pose, 0.0))
    from hinav.planning.perception import ObstacleView

    view = ObstacleView.from_scan(o.scan)
    path = backoff_path(p, o, view, np.array([2.0, 0.0]))
    assert path is not None
    start_d = float(view.distance(pose[None, :2])[0])
    s = np.linspace(0.0, path.length, 20)
    d = view.distance(path.point_at(s))
    assert np.all(d >= start_d - 1e-3)  # never closer than where it started
    assert d[-1] - 0.15 >= 0.1 + 0.05  # ends outside the margin plus the generator's extra
    np.testing.assert_allclose(path.start, pose[:2])
    # far from everything there is nothing to back off from
    far = Observation(
        time=0.0, pose=np.array([5.0, 0.0, 0.0]), velocity=np.zeros(2),
        scan=scan_of(box, np.array([5.0, 0.0, 0.0]), 0.0),
    )  # fmt: skip
    assert backoff_path(p, far, ObstacleView.from_scan(far.scan), None) is None


def test_goal_approach_from_beside_the_end_of_the_path() -> None:
    """At the global path's end but 0.4 m beside the goal (an avoidance that rejoined late),
    the layer drives a straight local path to the goal that stops there; with the goal
    within tolerance, or ``goal_approach: false``, it stays on the global path."""
    p = layer()
    far = disc((15.0, 2.0), 0.2)
    pose = np.array([20.0, 0.4, 0.0])
    out = p.plan(obs(pose, far, 0.0))
    assert out.reference.kind == "local" and out.info["planner_state"] == "approach"
    np.testing.assert_allclose(out.reference.path.start, pose[:2])
    np.testing.assert_allclose(out.reference.path.end, [20.0, 0.0])
    assert out.reference.stop_at_end
    # followed to its end, the layer is nominal again
    out = p.plan(obs(np.array([20.0, 0.01, -np.pi / 2]), far, 1.0))
    assert out.mode is Mode.NOMINAL and out.reference.kind == "global"

    assert layer(goal_approach=False).plan(obs(pose, far, 0.0)).reference.kind == "global"
    near = np.array([20.0, 0.15, 0.0])  # within the 0.2 m goal tolerance
    assert layer().plan(obs(near, far, 0.0)).reference.kind == "global"
    # far from the path's end (0.4 m beside it): tracking the global path rejoins it
    assert layer().plan(obs(np.array([10.0, 0.4, 0.0]), far, 0.0)).reference.kind == "global"
    # on the path 0.4 m before its end: an ordinary arrival, the path leads there
    on_path = layer().plan(obs(np.array([19.6, 0.02, 0.0]), far, 0.0))
    assert on_path.reference.kind == "global" and on_path.mode is Mode.NOMINAL


def test_goal_approach_is_not_taken_through_an_obstacle() -> None:
    p = layer()
    post = disc((20.0, 0.25), 0.05)  # between the robot and the goal
    out = p.plan(obs(np.array([20.0, 0.55, 0.0]), post, 0.0))
    assert out.info["planner_state"] != "approach"


def test_points_on_the_known_map_are_not_tracked() -> None:
    """A pillar of the prior map is that pillar, not a mover: its scan points are left out
    of the moving-obstacle tracker (``tracking.prior_margin``); a person beside it is not."""
    from hinav.core.distance import DistanceField
    from hinav.planning.perception import ObstacleView

    mask = np.zeros((80, 120), dtype=bool)
    rows, cols = np.mgrid[0:80, 0:120]
    mask[np.hypot(cols * 0.05 + 0.025 - 3.0, rows * 0.05 + 0.025 - 2.0 - 1.0) <= 0.1] = True
    prior = DistanceField.from_mask(mask, 0.05, origin=(0.0, -2.0))
    pillar, person = disc((3.0, 1.0), 0.1), disc((3.0, 0.3), 0.2)
    pose = np.array([1.0, 0.0, 0.0])
    view = ObstacleView.from_scan(scan_of(np.vstack([pillar, person]), pose, 0.0), prior)

    def planner(**tracking: float):  # type: ignore[no-untyped-def]
        ctx = StackContext(
            robot=ROBOT, global_path=PATH, goal=np.array([20.0, 0.0]), control_period=0.1,
            prior=prior,
        )  # fmt: skip
        return PLANNERS.get("improved-dwa")({"tracking": tracking}, ctx)

    kept = planner()._unmapped(view)
    assert len(kept) and np.all(np.linalg.norm(kept - [3.0, 1.0], axis=1) > 0.3)
    assert np.all(np.linalg.norm(kept - [3.0, 0.3], axis=1) < 0.25)  # the person's points
    assert len(planner(prior_margin=0.0)._unmapped(view)) == len(view.points)


def test_a_robot_standing_inside_the_margin_in_nominal_mode_backs_off() -> None:
    """Off the path and 0.05 m from a post after an evasion: the global path ahead is clear,
    so nothing asks for a replan, and the safety layer refuses every forward command. After
    ``stall_time`` of standing (a yaw-rate jitter is no progress) the layer backs off."""
    post = disc((1.0, 0.55), 0.05)
    pose = np.array([1.0, 0.3, 0.0])

    def stand(p, seconds: float):  # type: ignore[no-untyped-def]
        out = None
        for k in range(round(seconds / 0.1)):
            jitter = np.array([0.0, 0.1 if k % 2 else -0.1])
            o = Observation(
                time=0.1 * k, pose=pose, velocity=jitter, scan=scan_of(post, pose, 0.1 * k)
            )
            out = p.plan(o)
        return out

    out = stand(layer(), 1.5)
    assert out.mode is Mode.NOMINAL and out.reference.kind == "global"
    out = stand(layer(), 2.5)
    assert out.reference.kind == "local" and out.mode is Mode.AVOIDANCE
    end = out.reference.path.end
    assert np.linalg.norm(end - [1.0, 0.55]) > np.linalg.norm(pose[:2] - [1.0, 0.55]) + 0.05
    assert stand(layer(backoff=False), 2.5).reference.kind == "global"


def test_the_trace_names_the_state_and_the_transition_each_cycle() -> None:
    """Blocked ahead: a replan makes a local path; clear and back on the path after the
    dwell: rejoined; the log's ``planner_state`` keeps its old strings."""
    p = layer(min_avoid_time=1.0)
    box = disc((1.5, 0.0), 0.2)
    clear = p.plan(obs(np.array([0.0, 0.0, 0.0]), disc((3.0, 1.2), 0.2), 0.0), trace=True)
    assert clear.trace is not None
    assert (clear.trace["state"], clear.trace["transition"]) == ("nominal", "clear")
    out = p.plan(obs(np.array([0.0, 0.0, 0.0]), box, 0.1), trace=True)
    assert out.trace is not None
    assert (out.trace["state"], out.trace["transition"]) == ("avoidance", "local_path")
    assert out.trace["replan"]["reason"] == "blocked" and out.trace["mode"] == "avoidance"
    assert type(out.info["planner_state"]) is str and out.info["planner_state"] == "avoidance"
    held = p.plan(obs(np.array([0.05, 0.0, 0.0]), box, 0.2), trace=True)
    assert held.trace is not None and held.trace["transition"] == "follow"
    lp = out.reference.path
    for k, s in enumerate(np.arange(0.5, lp.length - 0.5, 0.5)):  # along it, the box there
        p.plan(obs(np.append(lp.point_at(s), 0.0), box, 0.3 + 0.1 * k))
    end = lp.end  # back on the global path, the way clear, the dwell passed
    back = p.plan(obs(np.array([end[0], end[1], 0.0]), np.zeros((0, 2)), 3.0), trace=True)
    assert back.trace is not None
    assert (back.trace["state"], back.trace["transition"]) == ("nominal", "rejoined")
    assert all(type(v) is str for v in (back.trace["state"], back.trace["transition"]))


def test_turning_to_and_fro_on_the_spot_is_a_stall() -> None:
    """A tracker that only turns the robot to and fro on the spot (rotate to heading and the
    MPC disagreeing over a path that curls) makes no progress: after stall_time plus a
    second the layer calls it stalled. Turning on one way (the safety layer turning the
    robot clear) is progress, and so is driving."""
    stall = layer().config.stall_time

    def run(yaw_at: Any, until: float, moved_at: float | None = None) -> float | None:
        p = layer()
        p.memory.still_since = p.memory.moved_since = 0.0
        p.memory.drive_anchor = np.array([1.0, 0.0, 0.0])
        t = 0.0
        while t < until:
            x = 1.0 + (0.2 if moved_at is not None and t >= moved_at else 0.0)
            pose = np.array([x, 0.0, yaw_at(t)])
            o = Observation(
                time=t,
                pose=pose,
                velocity=np.array([0.03 if int(t * 10) % 7 == 0 else 0.0, 1.0]),  # blips
                scan=scan_of(np.zeros((0, 2)), pose, t),
            )
            if p.stalled(o):
                return t
            t = round(t + 0.1, 10)
        return None

    to_and_fro = run(lambda t: 0.8 * np.sin(1.25 * t), 20.0)
    assert to_and_fro is not None and stall + 1.0 <= to_and_fro <= stall + 1.0 + 2.6
    assert run(lambda t: 0.5 * t, 6.0) is None  # one way round: 3 rad in 6 s
    late = run(lambda t: 0.8 * np.sin(1.25 * t), 20.0, moved_at=3.0)  # drove off at 3 s
    assert late is not None and late >= 3.0 + stall + 1.0
