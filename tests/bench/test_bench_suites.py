"""Suites and their seeded world generators: determinism and the properties of the worlds."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from hinav.bench.suites import (
    PAPER_SUITES,
    SUITES,
    GapScene,
    Method,
    RandomRouteWorld,
    SmokeWorld,
    Suite,
    corridor_exists,
    global_path_of,
    resolve_suites,
    suite_table,
    trial_seed,
)
from hinav.core.collision import footprint_collides
from hinav.core.models import Footprint
from hinav.errors import InputError

INFLATED = 0.2 + 0.15 + 0.1  # obstacle + robot radius + safety margin [m]


def _centres(spec: dict[str, object]) -> np.ndarray:
    obstacles = spec["world"]["obstacles"]  # type: ignore[index]
    return np.array([o["circle"]["center"] for o in obstacles], dtype=float).reshape(-1, 2)


def test_trial_seed_is_deterministic_and_differs_between_trials() -> None:
    assert trial_seed(7, 3) == trial_seed(7, 3)
    seeds = {trial_seed(7, k) for k in range(50)}
    assert len(seeds) == 50
    assert trial_seed(7, 0) != trial_seed(8, 0)
    assert all(0 <= s < 2**32 for s in seeds)


@pytest.mark.parametrize("name", [*PAPER_SUITES, "smoke"])
def test_same_trial_and_seed_give_the_same_world_other_trials_differ(name: str) -> None:
    suite = SUITES.get(name)
    assert suite.spec(2, 11) == suite.spec(2, 11)
    assert suite.spec(2, 11) != suite.spec(3, 11)
    assert suite.spec(2, 11) != suite.spec(2, 12)


def test_generator_obstacle_lists_are_identical_for_the_same_trial_and_seed() -> None:
    gen = RandomRouteWorld()
    a, b = _centres(gen.spec(4, 0)), _centres(gen.spec(4, 0))
    np.testing.assert_array_equal(a, b)
    c = _centres(gen.spec(5, 0))
    assert a.shape != c.shape or not np.array_equal(a, c)


@pytest.mark.parametrize("trial", range(6))
def test_paper_planning_worlds(trial: int) -> None:
    suite = SUITES.get("paper-planning")
    spec = suite.spec(trial, 0)
    scn = suite.scenario(trial, 0)
    path = scn.global_path
    assert path is not None
    # a ~100 m route with 4-6 straight legs and 90 degree corners
    assert path.length == pytest.approx(100.0, abs=0.5)
    legs = len(spec["global_path"]["points"]) - 1
    assert 4 <= legs <= 6
    assert 1.5 <= spec["global_path"]["corner_radius"] <= 2.0
    # obstacles: circles of radius 0.2 on or near the path, a challenging number of them
    circles = scn.world.circles
    assert 15 <= len(circles) <= 45
    assert all(c.radius == pytest.approx(0.2) for c in circles)
    centres = np.array([c.center for c in circles])
    _, nearest = path.project_many(centres)
    lateral = np.linalg.norm(centres - nearest, axis=1)
    assert np.all(lateral < 2.0)
    assert np.mean(lateral < INFLATED) > 0.5  # most block the robot's swept band
    # start and goal are free and not crowded
    for p in (scn.start[:2], scn.goal[:2]):
        assert np.min(np.linalg.norm(centres - p, axis=1)) >= 2.0
    assert not footprint_collides(scn.robot.footprint, scn.start, scn.world.snapshot(0.0))
    goal_pose = np.array([*scn.goal[:2], 0.0])
    assert not footprint_collides(
        Footprint.circle(INFLATED - 0.2), goal_pose, scn.world.static_snapshot()
    )
    # a collision-free corridor with the full margin exists (checked independently on a
    # finer grid than the generator's)
    assert corridor_exists(path, centres, half_width=1.5, resolution=0.04)
    # the robot's parameters are the paper's
    assert scn.robot.safety_margin == pytest.approx(0.1)
    assert spec["robot"]["radius"] == pytest.approx(0.15)
    assert spec["robot"]["max_speed"] == pytest.approx(0.3)


def test_paper_tracking_uses_the_same_worlds_as_paper_planning() -> None:
    planning, tracking = SUITES.get("paper-planning"), SUITES.get("paper-tracking")
    assert planning.spec(1, 5) == tracking.spec(1, 5)
    exact = [m for m in tracking.methods if not m.scenario]
    assert [m.name for m in exact[:3]] == [
        "improved-dwa+pid",
        "improved-dwa+mpc",
        "improved-dwa+adaptive-mpc",
    ]
    assert [m.controller for m in exact] == [
        "pid", "mpc", "adaptive-mpc", "mpc", "adaptive-mpc", "adaptive-mpc",
    ]  # fmt: skip
    assert {m.planner for m in tracking.methods} == {"improved-dwa"}
    assert planning.default_trials == 20


def test_paper_tracking_runs_every_tracker_on_the_realistic_plant_too() -> None:
    """The realistic plant's methods are the exact plant's with robot.actuation set; the
    worlds are the same otherwise."""
    tracking = SUITES.get("paper-tracking")
    names = [m.name for m in tracking.methods]
    exact = [n for n in names if not n.startswith("realistic/")]
    assert [n for n in names if n.startswith("realistic/")] == [f"realistic/{n}" for n in exact]
    method = tracking.method("realistic/improved-dwa+adaptive-mpc")
    spec, plain = tracking.spec(2, 0, method), tracking.spec(2, 0)
    assert spec["robot"]["actuation"] == {"delay": 0.1, "time_constant": 0.1}
    assert {k: v for k, v in spec["robot"].items() if k != "actuation"} == plain["robot"]
    assert {k: v for k, v in spec.items() if k != "robot"} == {
        k: v for k, v in plain.items() if k != "robot"
    }
    scenario = tracking.scenario(2, 0, method)
    assert scenario.robot.actuation_delay == pytest.approx(0.1)
    mu = tracking.method("improved-dwa+mpc-mu")
    assert dict(mu.controller_params) == {"horizon": 10, "control_horizon": 4}


def test_route_legs_do_not_come_close_to_each_other() -> None:
    gen = RandomRouteWorld()
    for trial in range(10):
        pts = np.array(gen.spec(trial, 3)["global_path"]["points"])
        path = global_path_of(pts, 0.0)
        for i in range(len(pts) - 1):
            for j in range(i + 2, len(pts) - 1):
                a = global_path_of(pts[i : i + 2], 0.0).resample(0.5).points
                b = global_path_of(pts[j : j + 2], 0.0).resample(0.5).points
                d = np.min(np.linalg.norm(a[:, None] - b[None], axis=2))
                assert d >= gen.leg_separation - 0.5
        assert path.length > 95.0


def test_corridor_check_detects_a_wall_and_accepts_a_gap() -> None:
    path = global_path_of(np.array([[0.0, 0.0], [10.0, 0.0]]), 0.0)
    ys = np.arange(-1.6, 1.61, 0.35)  # discs every 0.35 m across the whole band: a wall
    wall = np.column_stack([np.full_like(ys, 5.0), ys])
    assert not corridor_exists(path, wall, half_width=1.5)
    # a gap of 1.0 m between centres (0.6 m between surfaces > 0.5 m needed) is passable
    gapped = np.array([y for y in wall if abs(y[1]) > 0.45])
    assert corridor_exists(path, gapped, half_width=1.5)
    # a gap of 0.8 m between centres is not (0.4 m between surfaces)
    narrow = np.vstack([gapped[gapped[:, 1] > 0] - [0, 0.1], gapped[gapped[:, 1] < 0] + [0, 0.1]])
    assert not corridor_exists(path, narrow, half_width=1.5)
    assert corridor_exists(path, np.zeros((0, 2)), half_width=1.5)


def test_scene1_gap_is_passable_and_on_the_path() -> None:
    gen = GapScene()
    for trial in range(8):
        a, b, c = gen.obstacles(trial, 0)
        centre_gap = float(np.linalg.norm(a - b))
        # the robot's diameter plus both margins fits between the discs' surfaces
        assert centre_gap - 2 * 0.2 >= 2 * (0.15 + 0.1) + 0.1
        assert abs(a[1]) < INFLATED  # A blocks the path
        assert b[1] < 0 < a[1] + 1e-9  # A left (or on), B right of the path
        assert c[0] - a[0] >= 3.5 and abs(c[1]) < INFLATED  # the last obstacle, on the path
    path = global_path_of(np.array([[0.0, 0.0], [12.0, 0.0]]), 0.0)
    assert corridor_exists(path, gen.obstacles(0, 0), half_width=1.0)


def test_scene2_has_a_person_crossing_the_path() -> None:
    suite = SUITES.get("scene-2")
    scn = suite.scenario(0, 0)
    (person,) = scn.world.moving
    assert person.radius == pytest.approx(0.25)
    ys = person.waypoints[:, 1]
    assert ys.min() < 0 < ys.max()  # crosses the path
    assert np.ptp(person.waypoints[:, 0]) >= 5.0  # and walks along it
    assert [m.name for m in suite.methods] == ["dwa+pid", "improved-dwa+adaptive-mpc"]
    assert "mean_error_x" in suite.metrics and "mean_error_y_global" in suite.metrics


def test_config_hash_covers_method_and_generator() -> None:
    m = Method(name="a", planner="none", controller="pid")
    s1 = Suite(name="t", description="", default_trials=1, methods=(m,), generator=SmokeWorld())
    s2 = Suite(
        name="t", description="", default_trials=1, methods=(m,), generator=SmokeWorld(version=2)
    )
    m2 = Method(name="a", planner="none", controller="pid", planner_params={"speed": 0.2})
    assert s1.config_hash(m) == s1.config_hash(m)
    assert s1.config_hash(m) != s2.config_hash(m)
    assert s1.config_hash(m) != s1.config_hash(m2)


def test_suite_refuses_duplicate_method_names_and_registry_refuses_duplicates() -> None:
    m = Method(name="a", planner="none", controller="pid")
    with pytest.raises(ValueError, match="duplicate"):
        Suite(name="t", description="", default_trials=1, methods=(m, m), generator=SmokeWorld())
    with pytest.raises(ValueError, match="already registered"):
        SUITES.register("smoke")(SUITES.get("smoke"))


def test_resolve_and_list_suites() -> None:
    assert [s.name for s in resolve_suites("all")] == list(PAPER_SUITES)
    assert [s.name for s in resolve_suites("smoke")] == ["smoke"]
    with pytest.raises(InputError, match=r"unknown suite 'nope' \(known: all, paper-planning"):
        resolve_suites("nope")
    names = [n for n, _ in suite_table()]
    assert set(PAPER_SUITES) <= set(names) and "smoke" in names and "all" in names
    assert suite_table() and all(desc for _, desc in suite_table())


def test_route_length_budget_matches_the_docstring() -> None:
    gen = RandomRouteWorld()
    spec = gen.spec(0, 0)
    # max_time = 1.8 x the nominal 333 s at 0.3 m/s
    assert spec["sim"]["max_time"] == pytest.approx(1.8 * 100.0 / 0.3, abs=0.01)
    assert math.isclose(spec["sim"]["control_period"], 0.1)


def test_through_gap_detects_passing_between_the_two_obstacles() -> None:
    from types import SimpleNamespace
    from typing import cast

    from hinav.bench.suites import through_gap
    from hinav.sim.episode import EpisodeResult

    suite = SUITES.get("scene-1")
    scn = suite.scenario(0, 0)
    a, b = (np.asarray(c.center) for c in scn.world.circles[:2])
    x = np.linspace(0.0, 12.0, 200)

    def fake(y: np.ndarray) -> EpisodeResult:
        cols = {"x": x, "y": y}
        log = cast(Any, type("L", (), {"__getitem__": lambda self, k: cols[k]})())
        return cast(EpisodeResult, SimpleNamespace(log=log, final_pose=np.array([12.0, y[-1], 0])))

    mid = 0.5 * (a[1] + b[1])
    assert through_gap(scn, fake(np.full_like(x, mid))) == {"through_gap": 1.0}
    assert through_gap(scn, fake(np.full_like(x, a[1] + 0.7))) == {"through_gap": 0.0}
    assert through_gap(scn, fake(np.full_like(x, b[1] - 0.7))) == {"through_gap": 0.0}
    assert suite.extra_metrics is through_gap
