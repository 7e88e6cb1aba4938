"""Global replanning on the rolling costmap (``hinav.nav.replanning``)."""

from __future__ import annotations

from pathlib import Path as FsPath
from typing import Any

import numpy as np
import pytest

from hinav.config import validate
from hinav.core.lidar import Scan
from hinav.core.models import Footprint, Robot, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.core.world import OccupancyGrid
from hinav.errors import InputError
from hinav.io.mapio import save_map
from hinav.nav.replanning import GlobalReplanner, ReplanningConfig
from hinav.planning.global_planner import plan_global_path
from hinav.scenario.spec import ScenarioSpec, build_scenario
from hinav.sim.episode import run_episode

RES = 0.1  # [m]
ROBOT = Robot(model=Unicycle(), footprint=Footprint.circle(0.15), safety_margin=0.1)
START = np.array([1.0, 2.5, 0.0])
GOAL = np.array([7.0, 2.5])


def island_map() -> OccupancyGrid:
    """8 m x 5 m, outer walls, an island at x in [3, 5], y in [1.5, 3.5] [m]: two ways
    of the same length round it (mirror images in y = 2.5)."""
    data = np.zeros((50, 80), dtype=np.int16)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    data[15:35, 30:50] = 100
    return OccupancyGrid(data=data, resolution=RES)


def no_scan(pose: np.ndarray, t: float) -> Scan:
    """A scan with one beam at the robot that sees nothing within 0.01 m of clearing."""
    return Scan(
        time=t,
        pose=pose,
        sensor_pose=pose,
        angles=np.zeros(0),
        ranges=np.zeros(0),
        range_max=5.0,
    )


def observation(pose: np.ndarray, t: float, scan: Scan | None = None) -> Observation:
    return Observation(
        time=t, pose=pose, velocity=np.zeros(2), scan=scan if scan is not None else no_scan(pose, t)
    )


def replanner(**cfg: Any) -> GlobalReplanner:
    config = validate(ReplanningConfig, {"enabled": True, **cfg})
    return GlobalReplanner(config, island_map(), ROBOT, GOAL, 0.05)


def first_path() -> Path:
    return plan_global_path(
        island_map(), ROBOT.footprint, START, GOAL, margin=ROBOT.safety_margin
    ).resample(0.05)


def mirrored(path: Path) -> Path:
    pts = path.points.copy()
    pts[:, 1] = 5.0 - pts[:, 1]
    return Path(pts)


def side(path: Path) -> float:
    """The mean y [m] of the path's middle (above the island > 2.5 > below)."""
    mid = path.points[(path.points[:, 0] > 3.5) & (path.points[:, 0] < 4.5)]
    return float(np.mean(mid[:, 1]))


def test_a_replan_that_finds_an_equal_way_keeps_the_current_path() -> None:
    path = first_path()
    for current in (path, mirrored(path)):  # either of the two equal ways
        rp = replanner()
        event = rp.replan(observation(START, 0.0), current, 0, "periodic")
        assert event.path is not None
        assert not event.adopted and event.why == "kept"
        assert abs(event.current_cost - event.new_cost) < 0.3  # about as long
        assert rp.stats.adopted == 0


def test_a_clearly_cheaper_way_replaces_the_current_path() -> None:
    # the current path: far round the island's top, then back down to the goal
    detour = Path(np.array([[1.0, 2.5], [1.0, 4.5], [7.0, 4.5], [7.0, 2.5]])).resample(0.05)
    event = replanner().replan(observation(START, 0.0), detour, 0, "periodic")
    assert event.adopted and event.why == "cheaper"
    assert event.new_cost < event.current_cost - 1.0


def test_a_wall_the_scan_sees_across_the_way_makes_the_other_way_win() -> None:
    path = first_path()
    rp = replanner(obstacle_layer={"obstacle_max_range": 5.0, "raytrace_max_range": 5.0})
    above = side(path) > 2.5
    # a wall across the corridor the path takes, at x = 4, seen from x = 2.5
    ys = np.linspace(3.55, 4.95, 15) if above else np.linspace(0.05, 1.45, 15)
    here = np.array([2.5, 4.25 if above else 0.75, 0.0])
    rel = np.column_stack([np.full_like(ys, 4.0), ys]) - here[:2]
    seen = Scan(
        time=0.0,
        pose=here,
        sensor_pose=here,
        angles=np.arctan2(rel[:, 1], rel[:, 0]),
        ranges=np.hypot(rel[:, 0], rel[:, 1]),
        range_max=5.0,
    )
    rp.update(observation(here, 0.0, seen))
    event = rp.replan(observation(START, 0.0), path, 0, "blocked")
    assert event.adopted and event.why == "current_blocked"
    assert event.path is not None and (side(event.path) > 2.5) != above


def test_the_periodic_replan_runs_every_period() -> None:
    for period, expected in ((1.0, [0.0, 1.0, 2.0, 3.0]), (0.5, [0.5 * k for k in range(7)])):
        rp = replanner(period=period)
        path = first_path()
        for k in range(31):
            rp.step(observation(START, round(0.1 * k, 10)), path, 0, blocked=False)
        assert [round(e.time, 6) for e in rp.stats.events] == expected


def test_a_blocked_report_replans_at_once_then_at_most_every_blocked_interval() -> None:
    rp = replanner(period=None, blocked_interval=0.5)
    path = first_path()
    ran = []
    for k in range(20):
        t = round(0.1 * k, 10)
        event, timing = rp.step(observation(START, t), path, 0, blocked=k >= 3)
        assert "costmap_ms" in timing
        if event is not None:
            ran.append(t)
            assert event.reason == "blocked" and "global_plan_ms" in timing
    assert ran == [0.3, 0.8, 1.3, 1.8]


def test_bad_values_are_one_line_input_errors() -> None:
    base = {"start": [1.0, 2.5, 0.0], "goal": [7.0, 2.5]}
    for section, where in (
        ({"period": -1.0}, "replanning.period"),
        ({"min_gain_ratio": 2.0}, "replanning.min_gain_ratio"),
        ({"obstacle_layer": {"raytrace_max_range": 0.0}}, "replanning.obstacle_layer"),
        ({"planner": {"allow_unknown": "yes"}}, "replanning.planner.allow_unknown"),
        ({"enable": True}, "replanning.enable"),
    ):
        with pytest.raises(InputError) as info:
            validate(ScenarioSpec, {**base, "replanning": section}, source="s.yaml")
        assert where in str(info.value) and "\n" not in str(info.value)


# --------------------------------------------------------------------- closed loop


def walled_scenario(tmp: FsPath, replanning: dict[str, Any]) -> Any:
    """The island map known to the robot and a wall it does not know across the way its
    first path takes (above the island): it must replan and go round below."""
    save_map(tmp / "island.yaml", island_map())
    spec = {
        "name": "walled",
        "robot": {"model": "unicycle", "radius": 0.15, "safety_margin": 0.1, "max_speed": 0.5},
        "start": [1.0, 3.0, 0.0],
        "goal": [7.0, 3.0],
        "world": {
            "map": str(tmp / "island.yaml"),
            "obstacles": [{"box": {"center": [4.0, 4.25], "size": [0.2, 1.5]}}],
        },
        "sensor": {"lidar": {"range": 5.0, "beams": 180, "noise_std": 0.0}},
        "sim": {"max_time": 60.0},
        "replanning": replanning,
    }
    return build_scenario(validate(ScenarioSpec, spec))


def test_a_wall_unknown_to_the_prior_makes_the_robot_replan_and_reach_the_goal(
    tmp_path: FsPath,
) -> None:
    scn = walled_scenario(tmp_path, {"enabled": True, "period": None})
    first = plan_global_path(scn.prior_grid, scn.robot.footprint, scn.start, scn.goal, margin=0.1)
    assert side(first) > 2.5  # the first path goes above the island, into the wall
    res = run_episode(scn, planner="improved-dwa", controller="adaptive-mpc")
    assert res.success, res.status
    assert res.metrics["global_replans"] >= 1
    log = res.log
    y_mid = log["y"][(log["x"] > 3.5) & (log["x"] < 4.5)]
    assert np.all(y_mid < 2.5)  # it went round below
    # the first blocked report is answered by a replan the next cycle
    blocked = np.asarray(log["blocked"])
    plans = np.asarray(log["global_plans"])
    k = int(np.argmax(blocked > 0))
    assert blocked[k] > 0 and plans[k + 1] == plans[k] + 1
    # and the new path is handed over as the first: a new reference version
    assert np.any(np.diff(np.asarray(log["ref_version"])) > 0)
    again = run_episode(scn, planner="improved-dwa", controller="adaptive-mpc")
    for column in ("x", "y", "yaw", "global_plans", "global_replans"):  # seeded: bit for bit
        np.testing.assert_array_equal(again.log[column], log[column])


def test_replanning_off_leaves_the_first_path(tmp_path: FsPath) -> None:
    scn = walled_scenario(tmp_path, {"enabled": False})
    from hinav.scenario.stack import build_navigator

    nav = build_navigator(scn)
    assert nav.replanner is None
    assert nav.global_path is nav.initial_path


def test_the_readme_replanning_example_validates() -> None:
    import re

    readme = (FsPath(__file__).parents[2] / "README.md").read_text()
    (block,) = [
        b for b in re.findall(r"```yaml\n(.*?)```", readme, flags=re.S) if "replanning:" in b
    ]
    from hinav.io.yamlio import parse_yaml

    data = parse_yaml(block)
    spec = validate(ScenarioSpec, {"start": [0.0, 0.0, 0.0], "goal": [1.0, 0.0], **data})
    assert spec.replanning.enabled and spec.replanning.obstacle_layer.raytrace_max_range == 5.0
