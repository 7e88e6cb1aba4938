"""Scenario validation: every bad key is one InputError naming its file and path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hinav.errors import InputError
from hinav.scenario.spec import builtin_scenarios, load_scenario

GOOD = """
name: t
robot: {model: unicycle, radius: 0.15, max_speed: 0.3}
start: [0.0, 0.0, 0.0]
goal: [8.0, 0.0]
global_path: {points: [[0, 0], [8, 0]]}
world:
  bounds: [-2, -3, 10, 3]
  obstacles:
    - circle: {center: [4.0, 1.0], radius: 0.2}
    - polygon: {points: [[5, -2], [6, -2], [6, -1]]}
    - box: {center: [2, -2], size: [1, 0.5]}
    - moving: {circle: {radius: 0.25}, waypoints: [[6, -2], [6, 2]], speed: 0.4}
sim: {dt: 0.02, control_period: 0.1}
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


def test_good_scenario_builds(tmp_path: Path) -> None:
    scn = load_scenario(write(tmp_path, GOOD))
    assert scn.name == "t"
    assert len(scn.world.circles) == 1 and len(scn.world.polygons) == 2
    assert len(scn.world.moving) == 1
    assert scn.global_path is not None
    assert scn.global_path.length == pytest.approx(8.0)
    np.testing.assert_allclose(np.diff(scn.global_path.s), 0.05)


@pytest.mark.parametrize("builtin", builtin_scenarios())
def test_builtin_scenarios_load(builtin: str) -> None:
    scn = load_scenario(builtin)
    assert scn.global_path is not None or scn.world.grid is not None


@pytest.mark.parametrize(
    ("replace", "field", "message"),
    [
        ("radius: 0.15, max_speed: 0.3", "robot.max_speed", "valid number"),
        ("max_speed: 0.3}", "robot.wheel_count", "unknown key"),
        ("radius: 0.2}", "world.obstacles[0].circle.radius", "greater than 0"),
        ("speed: 0.4}", "world.obstacles[3].moving.speed", "finite number"),
        ("start: [0.0, 0.0, 0.0]", "start", "valid number"),
        ("control_period: 0.1}", "sim", "multiple of dt"),
        ("bounds: [-2, -3, 10, 3]", "world.bounds", "valid number"),
    ],
)
def test_bad_fields_are_named(tmp_path: Path, replace: str, field: str, message: str) -> None:
    bad = {
        "robot.max_speed": GOOD.replace(replace, 'radius: 0.15, max_speed: "fast"'),
        "robot.wheel_count": GOOD.replace(replace, "max_speed: 0.3, wheel_count: 4}"),
        "world.obstacles[0].circle.radius": GOOD.replace(replace, "radius: -0.2}"),
        "world.obstacles[3].moving.speed": GOOD.replace(replace, "speed: .nan}"),
        "start": GOOD.replace(replace, "start: [0.0, zero, 0.0]"),
        "sim": GOOD.replace(replace, "control_period: 0.11}"),
        "world.bounds": GOOD.replace(replace, "bounds: [-2, -3, 10, true]"),
    }[field]
    path = write(tmp_path, bad)
    with pytest.raises(InputError) as info:
        load_scenario(path)
    text = str(info.value)
    assert str(path) in text
    assert field in text
    assert message in text
    assert "\n" not in text


def test_impossible_start_and_goal(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"start: .*collides"):
        load_scenario(
            write(tmp_path, GOOD.replace("start: [0.0, 0.0, 0.0]", "start: [4.0, 0.9, 0.0]"))
        )
    with pytest.raises(InputError, match=r"goal: .*inside an obstacle"):
        load_scenario(write(tmp_path, GOOD.replace("goal: [8.0, 0.0]", "goal: [4.0, 1.0]")))
    with pytest.raises(InputError, match=r"start: .*outside"):
        load_scenario(
            write(tmp_path, GOOD.replace("start: [0.0, 0.0, 0.0]", "start: [40.0, 0.0, 0.0]"))
        )


def test_yaml_syntax_error_names_line(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("goal: [8.0, 0.0]", "goal: [8.0, 0.0"))
    with pytest.raises(InputError, match=r"line \d+"):
        load_scenario(path)


def test_missing_file_and_not_a_mapping(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="file not found"):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(InputError, match="mapping"):
        load_scenario(write(tmp_path, "- 1\n- 2\n"))


def test_missing_map_file_is_named(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("bounds: [-2, -3, 10, 3]", "map: maps/none.yaml"))
    with pytest.raises(InputError, match=r"world\.map: map file not found"):
        load_scenario(path)


def test_unknown_builtin_lists_the_known() -> None:
    with pytest.raises(InputError, match="built-in"):
        load_scenario("no-such-scenario")


def test_a_builtin_name_wins_over_a_folder_of_that_name(tmp_path, monkeypatch) -> None:
    import pytest

    from hinav.errors import InputError
    from hinav.scenario.spec import resolve_scenario

    monkeypatch.chdir(tmp_path)
    (tmp_path / "aisle").mkdir()  # e.g. the output folder of hinav run aisle --out aisle
    assert resolve_scenario("aisle").name == "aisle.yaml"
    (tmp_path / "results").mkdir()
    with pytest.raises(InputError, match="is a folder, not a scenario file"):
        resolve_scenario("results")
