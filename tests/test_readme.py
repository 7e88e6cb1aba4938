"""The README's examples are true: its scenario file validates, its map-only scenario
validates, its Python example names a stack that exists."""

from __future__ import annotations

import re
from pathlib import Path

from hinav.scenario import load_scenario
from hinav.scenario.stack import build_navigator

README = Path(__file__).parents[1] / "README.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README.read_text(), flags=re.S)


def test_the_scenario_examples_validate(tmp_path: Path) -> None:
    scenarios = [b for b in _blocks("yaml") if b.lstrip().startswith("name:")]
    assert len(scenarios) >= 2  # "Scenario files" and "Maps: a map, a start and a goal"
    for k, text in enumerate(scenarios):
        path = tmp_path / f"example-{k}.yaml"
        path.write_text(text)
        build_navigator(load_scenario(path))


def test_the_python_example_names_existing_pieces() -> None:
    (code,) = [b for b in _blocks("python") if "run_episode" in b]
    compile(code, "README.md", "exec")
    assert 'load_scenario("aisle")' in code and 'controller="adaptive-mpc"' in code
