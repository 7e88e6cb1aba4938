"""Adding a component is one new file plus one registration line: the toy planner,
controller and critic of :mod:`toy_components` are picked by name through the normal entry
points (``run_episode``, ``hinav run`` / ``hinav list``, a DWA ``critics:`` table).

The toys are imported by a fixture (not at collection), so the registry-driven test lists
elsewhere see only the built-in components.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from types import ModuleType

import pytest
import yaml
from scenes import route, scenario
from typer.testing import CliRunner

from hinav.cli import app
from hinav.interfaces.registry import CONTROLLERS, PLANNERS
from hinav.planning.critics import CRITICS
from hinav.sim.episode import run_episode


@pytest.fixture(scope="module")
def toys() -> ModuleType:
    module = importlib.import_module("toy_components")
    assert "toy-straight" in PLANNERS and "toy-pursuit" in CONTROLLERS
    assert "toy-straightness" in CRITICS
    return module


def test_toy_planner_and_controller_drive_an_episode(toys: ModuleType) -> None:
    result = run_episode(scenario(obstacle=False), planner="toy-straight", controller="toy-pursuit")
    assert (result.planner, result.controller) == ("toy-straight", "toy-pursuit")
    assert result.status == "succeeded", result.metrics
    # the toy planner's speed (80 % of 0.3 m/s) reached the wheels: 5.5 m or more at 0.24 m/s
    assert max(result.log["v"]) <= 0.24 + 1e-9
    assert result.metrics["time_s"] > 5.5 / 0.24


def test_toy_components_through_the_cli(toys: ModuleType, tmp_path: Path) -> None:
    scn = tmp_path / "clear.yaml"
    scn.write_text(yaml.safe_dump(route(obstacle=False)))
    out = tmp_path / "out"
    runner = CliRunner()
    args = ["run", str(scn), "--planner", "toy-straight", "--controller", "toy-pursuit"]
    res = runner.invoke(app, [*args, "--out", str(out), "--no-plot", "--quiet"])
    assert res.exit_code == 0, res.output
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "succeeded"
    listed = runner.invoke(app, ["list"])
    assert listed.exit_code == 0
    assert "toy-straight" in listed.output and "toy-pursuit" in listed.output


def test_toy_critic_is_used_by_the_dwa(toys: ModuleType) -> None:
    critics = {"goal_distance": 0.2, "velocity": 0.1, "obstacle": 0.4, "toy-straightness": 0.3}
    before = toys.ToyStraightnessCritic.calls
    result = run_episode(
        scenario(), planner="improved-dwa", planner_params={"dwa": {"critics": critics}}
    )
    assert toys.ToyStraightnessCritic.calls > before
    assert result.status == "succeeded", result.metrics
