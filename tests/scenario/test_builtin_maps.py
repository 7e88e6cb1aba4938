"""A scenario may name a map shipped with hinav instead of a file."""

from __future__ import annotations

from pathlib import Path

import pytest

from hinav.errors import InputError
from hinav.scenario import load_scenario
from hinav.scenario.spec import builtin_maps

SCENE = "name: m\nstart: [2.5, 8.0, 0.0]\ngoal: [27.5, 2.5]\nworld: {{map: {map}}}\n"


def test_the_shipped_maps_are_listed() -> None:
    assert builtin_maps() == ["depot", "turtlebot3_world"]


def test_a_built_in_map_by_name_is_the_shipped_file(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(SCENE.format(map="depot"))
    by_name = load_scenario(tmp_path / "s.yaml").world.grid
    shipped = load_scenario("depot").world.grid
    assert by_name is not None and shipped is not None
    assert by_name.data.tobytes() == shipped.data.tobytes()
    assert by_name.resolution == shipped.resolution and by_name.origin == shipped.origin


def test_a_file_beside_the_scenario_wins_over_a_built_in_name(tmp_path: Path) -> None:
    (tmp_path / "depot").write_text("not a map: a file named like the built-in map")
    (tmp_path / "s.yaml").write_text(SCENE.format(map="depot"))
    with pytest.raises(InputError):
        load_scenario(tmp_path / "s.yaml")


def test_an_unknown_map_names_the_built_in_ones(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(SCENE.format(map="nope"))
    with pytest.raises(InputError) as err:
        load_scenario(tmp_path / "s.yaml")
    assert err.value.field == "world.map"
    assert "built-in maps: depot, turtlebot3_world" in err.value.reason
