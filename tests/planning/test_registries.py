"""Registering a component registers its config model: toy sub-goal selectors and critics
become nameable in a scenario, and every nested parameter is validated by its own model,
with errors naming the key's full path."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from pydantic import Field
from typer.testing import CliRunner

from hinav.cli import app
from hinav.config import Config, PosFloat, validate
from hinav.errors import InputError
from hinav.interfaces.registry import CONTROLLERS, PLANNERS
from hinav.planning.critics import CRITICS, CriticConfig, CriticInput, CriticParams
from hinav.planning.dwa import DWAConfig, DWAPlanner
from hinav.planning.perception import ObstacleView
from hinav.planning.subgoal import SUBGOALS, SubgoalChoice, SubgoalQuery, make_selector
from hinav.registry import Registry
from hinav.scenario.spec import load_scenario
from hinav.scenario.stack import build_navigator

SCENARIO = """
name: t
robot: {model: unicycle, radius: 0.15, max_speed: 0.3}
start: [0.0, 0.0, 0.0]
goal: [6.0, 0.0]
global_path: {points: [[0, 0], [6, 0]]}
world: {bounds: [-2, -3, 8, 3]}
sim: {dt: 0.02, control_period: 0.1}
"""


def scenario(tmp_path: Path, planner: str = "", controller: str = "") -> Path:
    text = SCENARIO + (f"planner: {planner}\n" if planner else "")
    text += f"controller: {controller}\n" if controller else ""
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


def refusal(path: Path) -> str:
    with pytest.raises(InputError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg and str(path) in msg, msg
    return msg


# ----------------------------------------------------------------- a toy sub-goal selector


class HalfwayConfig(Config):
    """The toy selector's one parameter."""

    fraction: PosFloat = Field(0.5, le=1.0, description="Share of the path ahead [-].")


class HalfwaySubgoal:
    """Toy selector: the point ``fraction`` of the way from the robot to the path's end."""

    name = "halfway"

    def __init__(self, config: HalfwayConfig) -> None:
        self.config = config

    def select(self, query: SubgoalQuery) -> SubgoalChoice:
        s = query.s_robot + self.config.fraction * (query.path.length - query.s_robot)
        return SubgoalChoice(points=query.path.point_at(np.array([s])), s=np.array([s]))


@pytest.fixture
def halfway() -> Iterator[None]:
    SUBGOALS.register("halfway", help="toy", config=HalfwayConfig)(HalfwaySubgoal)
    yield
    SUBGOALS.unregister("halfway")
    assert "halfway" not in SUBGOALS


def test_a_registered_selector_is_nameable_in_a_scenario(tmp_path: Path, halfway: None) -> None:
    path = scenario(tmp_path, "{name: dwa, subgoal: halfway, subgoal_params: {fraction: 0.25}}")
    scn = load_scenario(path)
    nav = build_navigator(scn)
    selector = nav.planner.selector  # type: ignore[attr-defined]
    assert isinstance(selector, HalfwaySubgoal)
    assert selector.config == HalfwayConfig(fraction=0.25)
    # its parameters are validated by its own model, with the full path
    path = scenario(tmp_path, "{name: dwa, subgoal: halfway, subgoal_params: {fraction: 2.0}}")
    msg = refusal(path)
    assert "planner.subgoal_params.fraction: Input should be less than or equal to 1" in msg
    path = scenario(tmp_path, "{name: dwa, subgoal: halfway, subgoal_params: {interval: 1.0}}")
    assert "planner.subgoal_params.interval: unknown key" in refusal(path)


def test_make_selector_is_a_registry_lookup(halfway: None) -> None:
    sel = make_selector("halfway", {"fraction": 0.75})
    assert isinstance(sel, HalfwaySubgoal) and sel.config.fraction == 0.75  # type: ignore[attr-defined]
    config = HalfwayConfig(fraction=0.1)
    assert make_selector("halfway", config).config is config  # type: ignore[attr-defined]
    with pytest.raises(InputError, match=r"planner.subgoal_params.fraction"):
        make_selector("halfway", {"fraction": 0.0})


def test_an_unknown_selector_is_refused_with_the_known_names(tmp_path: Path) -> None:
    msg = refusal(scenario(tmp_path, "{name: improved-dwa, subgoal: nearest}"))
    assert "planner.subgoal: unknown sub-goal selector 'nearest' (known: adaptive, fixed)" in msg
    with pytest.raises(InputError, match=r"unknown sub-goal selector 'nearest' \(known: "):
        make_selector("nearest")


def test_the_default_selector_takes_its_own_parameters(tmp_path: Path) -> None:
    # dwa defaults to the fixed selector, improved-dwa to the adaptive one
    msg = refusal(scenario(tmp_path, "{name: dwa, subgoal_params: {radius: 1.0}}"))
    assert "planner.subgoal_params.radius: unknown key" in msg
    nav = build_navigator(
        load_scenario(scenario(tmp_path, "{name: improved-dwa, subgoal_params: {radius: 1.0}}"))
    )
    assert nav.planner.selector.config.radius == 1.0  # type: ignore[attr-defined]


def test_the_cli_names_the_registered_selectors(halfway: None) -> None:
    runner = CliRunner()
    res = runner.invoke(app, ["run", "--subgoal", "nearest", "--quiet"])
    assert res.exit_code == 2
    assert "must be adaptive or fixed or halfway, not 'nearest'" in res.output
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0 and "sub-goal selectors" in res.output and "halfway" in res.output


# ----------------------------------------------------------------- nested planner sections


@pytest.mark.parametrize(
    ("planner", "message"),
    [
        ("{dwa: {v_samplez: 3}}", "planner.dwa.v_samplez: unknown key"),
        ("{dwa: {critics: {heading: -1.0}}}", "planner.dwa.critics.heading: Input should be"),
        ("{dwa: {generator: {stepp: 1}}}", "planner.dwa.generator.stepp: unknown key"),
        ("{dwa: {params: {obstacle: {rnge: 1}}}}", "planner.dwa.params.obstacle.rnge: unknown key"),
        ("{dwa: {params: {obstacle: {range: 0}}}}", "planner.dwa.params.obstacle.range: Input"),
        ("{dwa: {params: {obstacle_range: 200}}}", "planner.dwa.params.obstacle_range: Input"),
        ("{dwa: {params: {heading: 3}}}", "planner.dwa.params.heading: Input should be a valid"),
        ("{dwa: {params: {nope: 3}}}", "planner.dwa.params.nope: unknown key"),
        (
            "{dwa: {params: {goal_epsilon: 0.1, goal_distance: {epsilon: 0.2}}}}",
            "planner.dwa.params.goal_distance: goal_distance.epsilon is given twice "
            "(also as goal_epsilon)",
        ),
    ],
)
def test_a_bad_key_inside_planner_dwa_names_its_full_path(
    tmp_path: Path, planner: str, message: str
) -> None:
    # named: refused when the scenario is validated
    assert message in refusal(scenario(tmp_path, planner.replace("{", "{name: dwa, ", 1)))
    # no name: the parameters go to whichever planner runs, refused when it is built
    path = scenario(tmp_path, planner)
    with pytest.raises(InputError) as info:
        build_navigator(load_scenario(path))
    assert message in str(info.value) and str(path) in str(info.value)


def test_controller_parameters_are_checked_by_the_named_controller(tmp_path: Path) -> None:
    msg = refusal(scenario(tmp_path, controller="{name: pid, kp: 1.0, gain: 2}"))
    assert "controller.gain: unknown key" in msg
    # no name: the parameters go to whichever controller runs and are checked when built
    load_scenario(scenario(tmp_path, controller="{gain: 2}"))
    # an unknown name is left to the stack, which lists the known ones
    scn = load_scenario(scenario(tmp_path, controller="{name: nope}"))
    with pytest.raises(InputError, match=r"unknown controller 'nope' \(known: "):
        build_navigator(scn)


@pytest.mark.parametrize("registry", [PLANNERS, CONTROLLERS, SUBGOALS, CRITICS])
def test_every_registered_component_has_a_config_model(registry: Registry[object]) -> None:
    from hinav.scenario.stack import load_components

    load_components()
    for name in registry:
        model = registry.config(name)
        assert model is not None, name
        model.model_validate({})  # the defaults are valid


# ----------------------------------------------------------------- critics own their params


def test_a_critic_parameter_is_validated_by_its_own_model() -> None:
    with pytest.raises(InputError) as info:
        validate(DWAConfig, {"params": {"obstacle": {"mode": "ray"}}}, prefix="planner.dwa")
    assert "planner.dwa.params.obstacle.mode: Input should be 'arc' or 'clearance'" in str(
        info.value
    )
    params = CriticParams(obstacle={"range": 2.0}, goal_epsilon=0.1)
    assert params.sections["obstacle"].range == 2.0  # type: ignore[attr-defined]
    assert params.sections["goal_distance"].epsilon == 0.1  # type: ignore[attr-defined]
    # the flat spellings users wrote before the constants moved read and write the same
    assert params.obstacle_range == 2.0 and params.goal_epsilon == 0.1
    assert CriticParams(obstacle_range=2.0) == CriticParams(obstacle={"range": 2.0})


def test_preset_weights_are_the_critics_own() -> None:
    assert DWAConfig(critics="standard").weights() == {
        "heading": 0.2,
        "velocity": 0.1,
        "obstacle": 0.4,
    }
    assert DWAConfig().weights() == {
        "goal_distance": 0.2,
        "velocity": 0.1,
        "obstacle": 0.4,
        "curvature": 0.3,
    }
    cfg = DWAConfig(params={"obstacle": {"weight": 0.8}})
    assert cfg.weights()["obstacle"] == 0.8
    assert DWAConfig(critics={"heading": 1.0}).weights() == {"heading": 1.0}
    # a validated config survives its own dump (replace) unchanged
    assert cfg.replace(v_samples=5).params == cfg.params


class ClearanceGainConfig(CriticConfig):
    """Toy critic: ``gain x clearance``."""

    weight: float = 0.5
    gain: PosFloat = Field(1.0, le=10.0)
    flat_keys: ClassVar[dict[str, str]] = {"toy_gain": "gain"}


class ClearanceGainCritic:
    name = "clearance_gain"

    def score(self, data: CriticInput) -> np.ndarray:
        gain = data.params.section(self.name, ClearanceGainConfig).gain
        return np.asarray(gain * np.maximum(data.clearance, 0.0))


@pytest.fixture
def toy_critic() -> Iterator[None]:
    CRITICS.register("clearance_gain", config=ClearanceGainConfig)(ClearanceGainCritic)
    yield
    CRITICS.unregister("clearance_gain")


def test_a_registered_critic_scores_with_its_own_parameters(
    tmp_path: Path, toy_critic: None
) -> None:
    with pytest.raises(InputError, match=r"planner.dwa.params.clearance_gain.gain: Input should"):
        validate(DWAConfig, {"params": {"clearance_gain": {"gain": 20}}}, prefix="planner.dwa")
    with pytest.raises(InputError, match=r"planner.dwa.params.clearance_gain: Input should"):
        validate(DWAConfig, {"params": {"clearance_gain": 20}}, prefix="planner.dwa")
    assert DWAConfig(params={"toy_gain": 3.0}).params.toy_gain == 3.0  # its flat spelling
    # nameable in a scenario with its weight, and scoring with its own parameter
    scn = load_scenario(
        scenario(
            tmp_path,
            "{name: dwa, dwa: {critics: {velocity: 0.5, clearance_gain: 0.5}, "
            "params: {clearance_gain: {gain: 3.0}}}}",
        )
    )
    cfg = DWAConfig.model_validate(scn.spec.planner.params["dwa"])
    dwa = DWAPlanner(cfg, scn.robot, 0.1)
    view = ObstacleView(points=np.array([[1.0, 0.6]]))
    pose = np.zeros(3)
    field = dwa.field_for(view, pose[:2])
    res = dwa.evaluate(pose, np.zeros(2), np.array([3.0, 0.0]), field, np.zeros(2))
    assert res.ok
    (toy,) = [b for b in res.breakdown if b.name == "clearance_gain"]
    np.testing.assert_allclose(toy.raw, 3.0 * np.maximum(res.clearance, 0.0))
