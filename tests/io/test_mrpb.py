"""MRPB loader: tests, scene kinds, map geometry from the YAML origin, errors naming files."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from hinav.errors import InputError
from hinav.io import mrpb
from hinav.io.mapio import load_map

MRPB = mrpb.mrpb_dir()
needs_data = pytest.mark.skipif(not MRPB.is_dir(), reason=f"MRPB data not found at {MRPB}")


def _raw_p5(path: Path) -> np.ndarray:
    """The pixels of an 8-bit P5 PGM with one comment line, parsed by hand."""
    data = path.read_bytes()
    fields: list[bytes] = []
    pos = 0
    while len(fields) < 4:
        end = data.index(b"\n", pos)
        line = data[pos:end]
        pos = end + 1
        if not line.startswith(b"#"):
            fields += line.split()
    assert fields[0] == b"P5" and fields[3] == b"255"
    w, h = int(fields[1]), int(fields[2])
    return np.frombuffer(data[pos : pos + w * h], dtype=np.uint8).reshape(h, w)


def test_scene_kinds() -> None:
    assert mrpb.scene_kind("maze") == "static"
    assert mrpb.scene_kind("office02_partially_unknown") == "partially_unknown"
    assert mrpb.scene_kind("six_people") == "dynamic"
    with pytest.raises(InputError, match="unknown MRPB scene 'atrium'"):
        mrpb.scene_kind("atrium")


@needs_data
def test_the_tests_match_the_config_files() -> None:
    tests = mrpb.load_tests()
    assert len(tests) == 32
    assert all(t.available for t in tests)
    dynamic = [t for t in tests if t.kind == "dynamic"]
    assert {t.scene for t in dynamic} == set(mrpb.DYNAMIC_SCENES) and len(dynamic) == 7
    six = next(t for t in dynamic if t.scene == "six_people")
    assert (six.world_scene, six.prior_scene) == (None, None)
    mall = next(t for t in dynamic if t.scene == "shopping_mall_dynamic")
    assert (mall.world_scene, mall.prior_scene) == ("shopping_mall", "shopping_mall")
    office = next(t for t in tests if t.name == "office02-1")
    np.testing.assert_allclose(office.start, [-12.547, 8.542, 0.0])
    np.testing.assert_allclose(office.goal, [13.059, 1.702, 0.0])
    part = next(t for t in tests if t.scene == "office02_partially_unknown")
    assert (part.world_scene, part.prior_scene) == ("office02", "office02_partially_unknown")
    for scene in {t.scene for t in tests}:
        parsed = mrpb.parse_config(MRPB / "map10cm" / scene / "config.txt")
        mine = [t for t in tests if t.scene == scene]
        assert len(parsed) == len(mine)
        for (start, goal), t in zip(parsed, mine, strict=True):
            np.testing.assert_allclose(start, t.start)
            np.testing.assert_allclose(goal, t.goal)


@needs_data
@pytest.mark.parametrize("scene", ["office02", "maze"])
def test_an_occupied_pixel_lands_at_its_world_position(scene: str) -> None:
    yaml_path = mrpb.map_yaml(scene)
    grid = load_map(yaml_path).grid
    pixels = _raw_p5(yaml_path.with_name("map.pgm"))
    h, w = pixels.shape
    assert grid.shape == (h, w) == (380, 380)
    assert grid.origin == (-19.0, -19.0) and grid.resolution == pytest.approx(0.1)
    # image row i is world row h - 1 - i (the first image row is the top of the map)
    occupied = np.argwhere(pixels == 0)
    free = np.argwhere(pixels == 254)
    for img_row, col in (occupied[0], occupied[len(occupied) // 2], occupied[-1]):
        x = -19.0 + (col + 0.5) * 0.1
        y = -19.0 + (h - 1 - img_row + 0.5) * 0.1
        assert grid.is_occupied(np.array([x, y]))
        assert not grid.is_occupied(np.array([x, y + 0.1])) or pixels[img_row - 1, col] == 0
    img_row, col = free[len(free) // 3]
    assert not grid.is_occupied(
        np.array([-19.0 + (col + 0.5) * 0.1, -19.0 + (h - img_row - 0.5) * 0.1])
    )
    # start and goal of every test are on free cells
    for t in mrpb.load_tests():
        if t.scene == scene:
            assert not grid.is_occupied(t.start[:2]) and not grid.is_occupied(t.goal[:2])


@needs_data
def test_the_partially_unknown_prior_misses_obstacles_of_the_world() -> None:
    world = load_map(mrpb.map_yaml("office02")).grid
    prior = load_map(mrpb.map_yaml("office02_partially_unknown")).grid
    missing = world.occupied & ~prior.occupied
    assert missing.sum() > 100  # obstacles the robot sees only by lidar
    assert not (prior.occupied & ~world.occupied).any()  # the prior adds none
    goal = next(t for t in mrpb.load_tests() if t.scene == "office02_partially_unknown").goal
    r, c = prior.world_to_cell(goal[:2])
    assert prior.data[r, c] == -1  # by design the goal is in unknown space of the prior


@needs_data
def test_map_yaml_errors() -> None:
    with pytest.raises(InputError, match="dynamic"):
        mrpb.map_yaml("office02_dynamic")
    with pytest.raises(InputError, match="unknown MRPB map set '2cm'"):
        mrpb.map_yaml("maze", "2cm")
    assert mrpb.map_yaml("maze", "5cm").parent.parent.name == "maps"


# ------------------------------------------------------------------------ errors


@pytest.fixture
def mrpb_copy(tmp_path: Path) -> Path:
    if not MRPB.is_dir():
        pytest.skip(f"MRPB data not found at {MRPB}")
    dst = tmp_path / "mrpb"
    dst.mkdir()
    shutil.copy(MRPB / "mrpb_start_goal.csv", dst / "mrpb_start_goal.csv")
    (dst / "map10cm" / "maze").mkdir(parents=True)
    shutil.copy(MRPB / "map10cm" / "maze" / "map.yaml", dst / "map10cm" / "maze" / "map.yaml")
    return tmp_path


def test_missing_files_are_named(mrpb_copy: Path) -> None:
    with pytest.raises(InputError, match=r"maze/map\.pgm: MRPB dataset file not found"):
        mrpb.map_yaml("maze", root=mrpb_copy)
    with pytest.raises(InputError, match=r"room02/map\.yaml: MRPB dataset file not found"):
        mrpb.map_yaml("room02", root=mrpb_copy)
    (mrpb_copy / "mrpb" / "mrpb_start_goal.csv").unlink()
    with pytest.raises(InputError, match=r"mrpb_start_goal\.csv: MRPB dataset file not found"):
        mrpb.load_tests(mrpb_copy)


def test_malformed_csv_rows_are_named(mrpb_copy: Path) -> None:
    path = mrpb_copy / "mrpb" / "mrpb_start_goal.csv"
    lines = path.read_text().splitlines()
    good = "\n".join(lines) + "\n"
    assert lines[2].startswith("maze,2,0.630")
    path.write_text(good.replace(lines[2], lines[2].replace("0.630", "zero")))
    with pytest.raises(InputError, match=r"mrpb_start_goal\.csv: line 3: malformed row"):
        mrpb.load_tests(mrpb_copy)
    path.write_text(good.replace(lines[4], lines[4].replace("narrow_graph", "atrium")))
    with pytest.raises(InputError, match=r"line 5: unknown MRPB scene 'atrium'"):
        mrpb.load_tests(mrpb_copy)
    path.write_text(good + lines[1] + "\n")
    with pytest.raises(InputError, match=rf"line {len(lines) + 1}: repeated test maze 1"):
        mrpb.load_tests(mrpb_copy)
    path.write_text(good.replace("goal_yaw", "goal_heading"))
    with pytest.raises(InputError, match="missing column"):
        mrpb.load_tests(mrpb_copy)


def test_malformed_config_is_named(tmp_path: Path) -> None:
    cfg = tmp_path / "config.txt"
    cfg.write_text(
        '# Test 1\n<arg name="initial_pose_x" default="1.0"/>\n'
        '<arg name="initial_pose_y" default="2.0"/>\n<arg name="initial_pose_a" default="0"/>\n'
        '<arg name="goal_pose_x" default="3.0"/>\n<arg name="goal_pose_y" default="4.0"/>\n'
    )
    with pytest.raises(InputError, match=r"config\.txt: test 1: missing <arg> goal_pose_a"):
        mrpb.parse_config(cfg)
    cfg.write_text(cfg.read_text() + '<arg name="goal_pose_a" default="1.5"/>\n')
    [(start, goal)] = mrpb.parse_config(cfg)
    np.testing.assert_allclose(start, [1.0, 2.0, 0.0])
    np.testing.assert_allclose(goal, [3.0, 4.0, 1.5])


# ------------------------------------------------------------------------ pedestrians


def test_pedestrians_follow_the_gazebo_scripts() -> None:
    """six_people's actor1 walks (1, 5) -> (1, 0) in 20 s, turns for 5 s, walks back in
    20 s and turns for 5 s: a loop of two goals at 5 m / 20 s = 0.25 m/s; actor3's script
    of eight waypoints is a loop of seven (the last closes it) at its mean speed."""
    people = mrpb.pedestrians("six_people")
    assert len(people) == 6
    first = people[0]
    assert first["goals"] == [[1.0, 5.0], [1.0, 0.0]]
    assert first["speed"] == pytest.approx(0.25)
    assert (first["mode"], first["reactive"], first["body"]) == ("loop", True, "legs")
    third = people[2]
    assert len(third["goals"]) == 7 and third["goals"][0] == [-1.0, 8.0]
    length = 5 + 1 + 18**0.5 + 2**0.5 + 8**0.5 + 1 + 3
    assert third["speed"] == pytest.approx(round(length / 80.0, 6))
    assert [len(mrpb.pedestrians(s)) for s in ("office02_dynamic", "shopping_mall_dynamic")] == [
        2,
        2,
    ]
    with pytest.raises(InputError, match="no pedestrians"):
        mrpb.pedestrians("maze")


@needs_data
@pytest.mark.parametrize("scene", ["office02_dynamic", "shopping_mall_dynamic"])
def test_pedestrians_keep_walking_their_loops_on_the_map(scene: str) -> None:
    """Every leg of every loop is free on the scene's map, and with PEDESTRIAN_CROWD each
    pedestrian goes on round its loop for 300 s (none stalls at a wall)."""
    from hinav.core.distance import DistanceField
    from hinav.core.world import OccupancyGrid, World
    from hinav.scenario.world import CrowdConfig, PersonSpec
    from hinav.sim.crowd import Crowd

    world_scene = mrpb.DYNAMIC_MAPS[scene]
    assert world_scene is not None
    g = load_map(mrpb.map_yaml(world_scene)).grid
    grid = OccupancyGrid(
        data=g.data, resolution=g.resolution, origin=g.origin, unknown_is_occupied=True
    )
    field = DistanceField(grid)
    people = [PersonSpec.model_validate(p) for p in mrpb.pedestrians(scene)]
    for person in people:
        loop = np.array([*person.goals, person.goals[0]])
        along = np.linspace(0.0, 1.0, 50)[:, None, None]
        points = loop[:-1] + along * (loop[1:] - loop[:-1])
        assert field.query(points.reshape(-1, 2)).min() >= person.radius
    world = World(bounds=grid.extent, grid=grid)
    crowd = Crowd(people, CrowdConfig.model_validate(mrpb.PEDESTRIAN_CROWD), world._static)
    laps = np.zeros(len(people))
    last = crowd.targets.copy()
    for k in range(15_000):
        crowd.step(k * 0.02, 0.02, np.array([100.0, 100.0, 0.0]), 0.15)
        laps += (crowd.targets != last) / np.array([len(p.goals) for p in people])
        last = crowd.targets.copy()
    assert laps.min() >= 2.0
