"""The social force model: its terms by hand, goal sequencing, reacting to the robot,
determinism, the YAML schema, legs in the lidar, and the people in the snapshot."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from hinav.core.world import OccupancyGrid, PolygonObstacle, World
from hinav.errors import InputError
from hinav.scenario.spec import ScenarioSpec, build_scenario, load_scenario
from hinav.scenario.world import CrowdConfig, PersonSpec
from hinav.sim.crowd import Crowd, anisotropy
from hinav.sim.simulator import STRUCK_AT_REST, Simulator, Status

FAR = np.array([1e3, 1e3])  # [m] a robot position too far to matter


def person(**kw: object) -> PersonSpec:
    return PersonSpec.model_validate(kw)


def empty(bounds: tuple[float, float, float, float] = (-50, -50, 50, 50)) -> World:
    return World(bounds=bounds)


# ------------------------------------------------------------------ the terms by hand


def test_driving_people_wall_and_robot_terms_by_hand() -> None:
    """Two people 1 m apart walking along +x under a wall 1 m above them, a robot 1 m
    below the first; the defaults tau 0.5 s, A 2 m/s^2, B 0.3 m, lambda 0.35, wall
    10 m/s^2 / 0.2 m, robot 5 m/s^2 / 0.5 m."""
    wall = PolygonObstacle(np.array([[-20.0, 1.0], [20.0, 1.0], [20.0, 2.0], [-20.0, 2.0]]))
    world = World(bounds=(-30, -30, 30, 30), polygons=(wall,))
    people = [
        person(goals=[[10.0, 0.0]], start=[0.0, 0.0], speed=1.2),
        person(goals=[[10.0, 0.0]], start=[1.0, 0.0], speed=1.2, reactive=False),
    ]
    crowd = Crowd(people, CrowdConfig(), world.static_snapshot())
    f = crowd.forces(np.array([0.0, -1.0]), 0.15)

    # driving: (v0 e - v) / tau from rest, e = +x
    np.testing.assert_allclose(f.driving, [[1.2 / 0.5, 0.0], [1.2 / 0.5, 0.0]])
    # people: 2 exp((0.25 + 0.25 - 1) / 0.3) along the line between them; person 1 is
    # ahead of person 0 (weight 1), person 0 behind person 1 (weight lambda = 0.35)
    a = 2.0 * math.exp(-0.5 / 0.3)
    np.testing.assert_allclose(f.people, [[-a, 0.0], [0.35 * a, 0.0]], atol=1e-15)
    # wall: the box's lower edge is 1 m away, straight up: 10 exp((0.25 - 1) / 0.2) down
    w = 10.0 * math.exp(-0.75 / 0.2)
    np.testing.assert_allclose(f.walls, [[0.0, -w], [0.0, -w]], atol=1e-15)
    # robot: below person 0 at 1 m, at right angles to its way (cos phi = 0, weight
    # 0.35 + 0.65 / 2); person 1 is oblivious
    r = 5.0 * math.exp((0.25 + 0.15 - 1.0) / 0.5) * (0.35 + 0.65 * 0.5)
    np.testing.assert_allclose(f.robot, [[0.0, r], [0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(f.total, f.driving + f.people + f.walls + f.robot)


def test_the_robot_term_at_an_angle_by_hand() -> None:
    """Person at (1, 0) walking +x, robot at (0, -1) behind and to its right:
    d = sqrt(2), cos phi = -1/sqrt(2)."""
    crowd = Crowd(
        [person(goals=[[10.0, 0.0]], start=[1.0, 0.0])], CrowdConfig(), empty().static_snapshot()
    )
    f = crowd.forces(np.array([0.0, -1.0]), 0.15)
    d = math.sqrt(2.0)
    weight = 0.35 + 0.65 * 0.5 * (1.0 - 1.0 / d)
    magnitude = 5.0 * math.exp((0.4 - d) / 0.5) * weight
    np.testing.assert_allclose(f.robot, [[magnitude / d, magnitude / d]], rtol=1e-12)


def test_anisotropy_is_one_ahead_and_lambda_behind() -> None:
    np.testing.assert_allclose(anisotropy(np.array([1.0, 0.0, -1.0]), 0.2), [1.0, 0.6, 0.2])


def test_an_occupancy_grid_wall_repels_like_the_polygon() -> None:
    """A row of occupied 0.1 m cells with its lower face at y = 1: the distance field is
    exact along the grid's axis, so the force is the polygon's, 10 exp(-0.75 / 0.2)."""
    data = np.zeros((40, 40), dtype=np.int16)
    data[30, :] = 100  # cells y in [1.0, 1.1) with origin y = -2
    grid = OccupancyGrid(data=data, resolution=0.1, origin=(-2.0, -2.0))
    world = World(bounds=(-2, -2, 2, 2), grid=grid)
    crowd = Crowd([person(goals=[[0.05, 0.0]], start=[0.05, 0.0])], CrowdConfig(), world._static)
    f = crowd.forces(FAR, 0.15)
    np.testing.assert_allclose(f.walls, [[0.0, -10.0 * math.exp(-0.75 / 0.2)]], rtol=1e-9)


def test_a_deep_overlap_pushes_hard_but_finitely() -> None:
    cfg = CrowdConfig(person_range=0.01, wall_range=0.01)
    wall = PolygonObstacle(np.array([[-1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-1.0, 1.0]]))
    world = World(bounds=(-5, -5, 5, 5), polygons=(wall,))
    people = [
        person(goals=[[0.0, -3.0]], start=[0.0, -0.5]),
        person(goals=[[0.0, -3.0]], start=[0.01, -0.5]),
        person(goals=[[0.0, -3.0]], start=[0.5, 0.2]),  # inside the wall
    ]
    crowd = Crowd(people, cfg, world.static_snapshot())
    f = crowd.forces(FAR, 0.15)
    assert np.all(np.isfinite(f.total))
    assert f.people[0, 0] < 0 < f.people[1, 0]  # pushed apart
    assert f.walls[2, 1] < 0  # out of the wall, through its nearest face (y = 0)
    walk(crowd, 0.2)
    assert np.all(np.isfinite(crowd.positions))
    assert np.hypot(*crowd.velocities.T).max() <= 1.3 * 1.2 + 1e-9


# ------------------------------------------------------------------ walking to goals


def walk(crowd: Crowd, seconds: float, robot: np.ndarray = FAR, dt: float = 0.02) -> np.ndarray:
    """Step ``crowd`` for ``seconds``; the positions ``(T, N, 2)`` [m] after each step."""
    out = []
    for k in range(round(seconds / dt)):
        crowd.step(k * dt, dt, np.array([robot[0], robot[1], 0.0]), 0.15)
        out.append(crowd.positions.copy())
    return np.array(out)


def test_a_person_walks_to_its_goals_and_turns_back_pingpong() -> None:
    crowd = Crowd(
        [person(goals=[[0.0, 0.0], [4.0, 0.0]], speed=1.0)],
        CrowdConfig(),
        empty().static_snapshot(),
    )
    assert crowd.targets.tolist() == [1]  # starts on the first goal, walks to the second
    xs = walk(crowd, 12.0)[:, 0, 0]
    first_turn = int(np.argmax(xs))
    assert xs[first_turn] > 4.0 - 0.3 - 1e-9  # reached the goal radius of (4, 0)
    back = xs[first_turn:]
    assert back.min() < 0.3  # walked back to (0, 0)
    assert xs[-1] > back.min() + 0.5  # and turned again
    # cruising at its desired speed in between, never above 1.3 v0
    speeds = np.abs(np.diff(xs)) / 0.02
    assert speeds.max() <= 1.3 + 1e-9
    assert speeds[100:150] == pytest.approx(1.0, abs=0.02)


def test_loop_and_once_modes() -> None:
    square = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]]
    loop = Crowd([person(goals=square, mode="loop")], CrowdConfig(), empty().static_snapshot())
    seen = [int(loop.targets[0])]
    for k in range(1500):
        loop.step(k * 0.02, 0.02, np.array([*FAR, 0.0]), 0.15)
        if int(loop.targets[0]) != seen[-1]:
            seen.append(int(loop.targets[0]))
    assert seen[:5] == [1, 2, 0, 1, 2]  # on to the first goal after the last

    once = Crowd([person(goals=square, mode="once")], CrowdConfig(), empty().static_snapshot())
    end = walk(once, 20.0)[-1, 0]
    np.testing.assert_allclose(end, [3.0, 3.0], atol=0.05)  # stays at the last goal
    assert np.hypot(*once.velocities[0]) < 1e-3


def test_a_person_stands_still_before_its_start_time() -> None:
    crowd = Crowd(
        [person(goals=[[5.0, 0.0]], start=[0.0, 0.0], start_time=1.0)],
        CrowdConfig(),
        empty().static_snapshot(),
    )
    path = walk(crowd, 2.0)
    np.testing.assert_array_equal(path[:50, 0], 0.0)  # steps starting at 0 .. 0.98 s
    assert path[-1, 0, 0] > 0.3


def test_a_person_keeps_off_a_wall_it_walks_along() -> None:
    wall = PolygonObstacle(np.array([[-20.0, 0.5], [20.0, 0.5], [20.0, 1.0], [-20.0, 1.0]]))
    world = World(bounds=(-30, -30, 30, 30), polygons=(wall,))
    crowd = Crowd(
        [person(goals=[[10.0, 0.2]], start=[0.0, 0.2])], CrowdConfig(), world.static_snapshot()
    )
    ys = walk(crowd, 6.0)[:, 0, 1]
    assert ys.max() <= 0.2  # never nearer to it than at the start (0.05 m)
    assert ys[-1] < 0.2 - 0.05  # pushed away from it, though its goal is at y = 0.2


# ------------------------------------------------------------------ the robot


def crossing(reactive: bool, **extra: object) -> ScenarioSpec:
    """A robot standing at (4, 0.1) in the way of a person walking from (0, 0) to (8, 0)."""
    data = {
        "name": "crossing",
        "robot": {"radius": 0.3, "max_speed": 1.0},
        "start": [4.0, 0.1, 0.0],
        "goal": [4.0, 4.0],
        "world": {
            "bounds": [-2.0, -5.0, 10.0, 5.0],
            "people": [
                {"goals": [[8.0, 0.0]], "start": [0.0, 0.0], "mode": "once", "reactive": reactive}
            ],
        },
        "sim": {"max_time": 20.0},
        **extra,
    }
    return ScenarioSpec.model_validate(data)


def stand(sim: Simulator, seconds: float) -> np.ndarray:
    """Hold the robot still; the person's positions after each control period."""
    out = []
    for _ in range(round(seconds / sim.settings.control_period)):
        *_, terminated, truncated, _ = sim.step(np.zeros(2))
        assert sim.crowd is not None
        out.append(sim.crowd.positions[0].copy())
        if terminated or truncated:
            break
    return np.array(out)


def test_a_reactive_person_walks_round_a_robot_standing_in_its_way() -> None:
    sim = Simulator(build_scenario(crossing(reactive=True)))
    sim.reset(seed=0)
    path = stand(sim, 12.0)
    assert sim.status is Status.RUNNING
    gap = np.hypot(path[:, 0] - 4.0, path[:, 1] - 0.1) - 0.25 - 0.3
    assert gap.min() > 0.05  # kept clear of the robot
    assert path[:, 1].min() < -0.3  # by stepping aside (the robot is 0.1 m to its left)
    np.testing.assert_allclose(path[-1], [8.0, 0.0], atol=0.1)  # and went on to its goal


def test_an_oblivious_person_walks_into_the_robot_standing_still() -> None:
    sim = Simulator(build_scenario(crossing(reactive=False)))
    sim.reset(seed=0)
    path = stand(sim, 12.0)
    assert sim.status is Status.COLLIDED
    assert sim.collision_reason == STRUCK_AT_REST
    assert np.abs(path[:, 1]).max() < 1e-9  # never deviated from its line
    assert path[-1, 0] < 4.0


# ------------------------------------------------------------------ determinism


def busy(seed_noise: float = 0.1) -> ScenarioSpec:
    people = [
        {"goals": [[0.0, -3.0], [0.0, 3.0]], "speed": 1.1},
        {"goals": [[-3.0, 0.5], [3.0, 0.5]], "speed": 1.3, "body": "legs"},
        {"goals": [[3.0, -2.0], [-3.0, 2.0]], "speed": 0.9, "reactive": False},
    ]
    return ScenarioSpec.model_validate(
        {
            "start": [-4.0, -4.0, 0.0],
            "goal": [4.0, 4.0],
            "world": {
                "bounds": [-6.0, -6.0, 6.0, 6.0],
                "obstacles": [{"circle": {"center": [1.0, 1.5], "radius": 0.3}}],
                "people": people,
                "crowd": {"speed_noise": seed_noise},
            },
        }
    )


def trajectories(spec: ScenarioSpec, seed: int) -> np.ndarray:
    sim = Simulator(build_scenario(spec))
    sim.reset(seed=seed)
    out = []
    for _ in range(100):
        sim.step(np.array([0.5, 0.2]))
        assert sim.crowd is not None
        out.append(np.concatenate([sim.crowd.positions, sim.crowd.velocities]))
    return np.array(out)


def test_the_same_seed_gives_the_same_trajectories_bit_for_bit() -> None:
    a = trajectories(busy(), seed=3)
    b = trajectories(busy(), seed=3)
    np.testing.assert_array_equal(a, b)
    c = trajectories(busy(), seed=4)  # the speed noise is drawn from the seed
    assert not np.array_equal(a, c)


def test_reset_puts_everyone_back() -> None:
    sim = Simulator(build_scenario(busy()))
    sim.reset(seed=5)
    first = [sim.step(np.zeros(2))[0].scan.ranges.copy() for _ in range(20)]
    sim.reset(seed=5)
    again = [sim.step(np.zeros(2))[0].scan.ranges.copy() for _ in range(20)]
    np.testing.assert_array_equal(np.array(first), np.array(again))


# ------------------------------------------------------------------ schema


YAML = """
name: people
start: [0.0, 0.0, 0.0]
goal: [8.0, 0.0]
world:
  bounds: [-2, -4, 10, 4]
  people:
    - {goals: [[6, -3], [6, 3]], speed: 1.2, radius: 0.25, mode: pingpong, body: legs}
    - {goals: [[2, 2], [7, 2]], start: [3, 2], start_time: 2.0, reactive: false, mode: loop}
  crowd: {relaxation_time: 0.4, person_strength: 2.5, wall_range: 0.25, goal_radius: 0.5}
"""


def test_a_scenario_with_people_validates(tmp_path: Path) -> None:
    path = tmp_path / "people.yaml"
    path.write_text(YAML)
    scn = load_scenario(path)
    people = scn.spec.world.people
    assert [p.body for p in people] == ["legs", "disc"]
    assert people[1].start == (3.0, 2.0) and not people[1].reactive
    assert scn.spec.world.crowd.relaxation_time == 0.4
    assert scn.spec.world.crowd.robot_range == 0.5  # a default
    assert scn.world.moving == ()  # people are the simulator's, not the static world's


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("speed: 1.2, radius", "speed: -1.2, radius", "world.people[0].speed"),
        ("body: legs}", "body: wheels}", "world.people[0].body"),
        ("mode: loop}", "mode: loop, colour: red}", "world.people[1].colour"),
        ("goals: [[2, 2], [7, 2]]", "goals: []", "world.people[1].goals"),
        ("goal_radius: 0.5", "goal_radius: 0.5, anisotropy: 2", "world.crowd.anisotropy"),
        ("start: [3, 2]", "start: [3, two]", "world.people[1].start"),
    ],
)
def test_a_malformed_person_is_one_line_naming_the_field(
    tmp_path: Path, old: str, new: str, field: str
) -> None:
    assert old in YAML
    path = tmp_path / "bad.yaml"
    path.write_text(YAML.replace(old, new))
    with pytest.raises(InputError) as info:
        load_scenario(path)
    assert info.value.field is not None and info.value.field.startswith(field)
    assert "\n" not in str(info.value)


def test_a_person_starting_on_the_robot_is_refused() -> None:
    spec = crossing(reactive=True)
    data = spec.model_dump()
    data["world"]["people"][0]["start"] = [4.2, 0.1]
    with pytest.raises(InputError, match="person starts on the robot") as info:
        build_scenario(ScenarioSpec.model_validate(data))
    assert info.value.field == "world.people[0].start"


# ------------------------------------------------------------------ what is seen


def lidar_scene(body: str) -> Simulator:
    """A person standing (it starts later) 2 m ahead of the robot, facing +x."""
    spec = ScenarioSpec.model_validate(
        {
            "start": [0.0, 0.0, 0.0],
            "goal": [0.0, 3.0],
            "sensor": {"lidar": {"beams": 1440, "range": 5.0}},
            "world": {
                "bounds": [-3.0, -3.0, 8.0, 4.0],
                "people": [{"goals": [[2.0, 0.0], [6.0, 0.0]], "start_time": 100.0, "body": body}],
            },
        }
    )
    sim = Simulator(build_scenario(spec))
    sim.reset(seed=0)
    return sim


def test_legs_are_two_small_arcs_in_the_scan_and_the_body_collides() -> None:
    sim = lidar_scene("legs")
    scan = sim.scan()
    pts = scan.points()
    # standing: the legs side by side, 0.15 m either side of the walking line (y = 0)
    legs = np.array([[2.0, 0.15], [2.0, -0.15]])
    near = np.hypot(*(pts[:, None, :] - legs[None]).transpose(2, 0, 1))
    assert len(pts) > 4
    np.testing.assert_allclose(near.min(axis=1), 0.06, atol=1e-6)  # every hit on a leg
    hits = np.bincount(near.argmin(axis=1), minlength=2)
    assert hits.min() >= 2  # both legs, each an arc of several beams
    ahead = int(np.argmin(np.abs(scan.angles)))
    assert not np.isfinite(scan.ranges[ahead])  # the beam between the legs passes
    # the collision check still sees the body disc
    snap = sim._snapshot()
    np.testing.assert_allclose(snap.circle_centers, [[2.0, 0.0]])
    np.testing.assert_allclose(snap.circle_radii, [0.25])
    assert snap.moving_circle_mask.tolist() == [True]


def test_a_disc_person_is_one_arc_at_its_body() -> None:
    scan = lidar_scene("disc").scan()
    ahead = int(np.argmin(np.abs(scan.angles)))
    assert scan.ranges[ahead] == pytest.approx(2.0 - 0.25)


def test_the_gait_swings_the_legs_ahead_and_behind() -> None:
    cfg = CrowdConfig()
    crowd = Crowd([person(goals=[[9.0, 0.0]], start=[0.0, 0.0], speed=1.0)], cfg, empty()._static)
    crowd.velocities = np.array([[1.0, 0.0]])
    crowd.walked = np.array([cfg.step_length / 2])  # mid-step: full swing
    left, right = crowd.leg_centers()[0]
    np.testing.assert_allclose(left, [cfg.stride, cfg.leg_offset])
    np.testing.assert_allclose(right, [-cfg.stride, -cfg.leg_offset])
    crowd.walked = np.array([1.5 * cfg.step_length])  # the next step: the other leg ahead
    left, right = crowd.leg_centers()[0]
    np.testing.assert_allclose(left, [-cfg.stride, cfg.leg_offset])


def test_people_are_moving_discs_of_the_snapshot_with_their_velocities() -> None:
    sim = Simulator(build_scenario(busy(0.0)))
    sim.reset(seed=0)
    for _ in range(5):
        sim.step(np.zeros(2))
    snap = sim._snapshot()
    assert sim.crowd is not None
    assert snap.moving_circle_mask.tolist() == [False, True, True, True]
    np.testing.assert_array_equal(snap.circle_centers[1:], sim.crowd.positions)
    np.testing.assert_array_equal(snap.circle_velocities[1:], sim.crowd.velocities)
    assert np.all(np.hypot(*snap.circle_velocities[1:].T) > 0.1)
    seen = sim._seen_snapshot()  # the legs person is two discs for the lidar
    assert seen.moving_circle_mask.tolist() == [False, True, True, True, True]


def test_no_people_leaves_the_simulator_as_it_was() -> None:
    spec = ScenarioSpec.model_validate({"start": [0.0, 0.0, 0.0], "goal": [3.0, 0.0]})
    sim = Simulator(build_scenario(spec))
    assert sim.crowd is None
    sim.reset(seed=0)
    assert sim._seen_snapshot() is sim._snapshot()


# ------------------------------------------------------------------ log and pictures


@pytest.mark.loop
def test_people_are_logged_and_drawn(tmp_path: Path) -> None:
    from hinav.sim.crowd import logged_positions
    from hinav.sim.episode import run_episode
    from hinav.viz.animate import Renderer, frame_states
    from hinav.viz.plots import plot_trajectory

    spec = busy(0.0).replace(sim={"max_time": 3.0})
    scn = build_scenario(spec)
    result = run_episode(scn, seed=0)
    cols = result.log.columns
    people = logged_positions(cols)
    assert people is not None and people.shape == (len(result.log), 3, 2)
    np.testing.assert_array_equal(people[0], [[0.0, -3.0], [-3.0, 0.5], [3.0, -2.0]])
    assert np.all(np.isfinite(cols["person1_vx"]))
    assert result.log.meta["people"] == ["person0", "person1", "person2"]
    # the same positions as a simulator driven with the logged commands
    sim = Simulator(scn)
    sim.reset(seed=0)
    assert sim.crowd is not None
    for i in range(len(result.log) - 1):
        np.testing.assert_array_equal(sim.crowd.positions, people[i])
        sim.step(np.array([cols["cmd_v"][i], cols["cmd_omega"][i]]))

    states = frame_states(cols, [], None, [], [0, len(result.log) - 1])
    assert states[-1].people is not None
    np.testing.assert_array_equal(states[-1].people, people[-1])
    renderer = Renderer(scn, size=(4.0, 4.0), dpi=40)
    try:
        with_people = renderer.draw(states[-1])
        without = renderer.draw(dataclasses.replace(states[-1], people=None))
    finally:
        renderer.close()
    assert not np.array_equal(with_people, without)  # the people are drawn
    out = plot_trajectory(
        tmp_path / "trajectory.png", scn.world, result.global_path, cols,
        start=scn.start, goal=scn.goal,
    )  # fmt: skip
    assert out.stat().st_size > 0
