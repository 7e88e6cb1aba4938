"""The search space: names resolved against the config models, bounds, overlays."""

from __future__ import annotations

import math
from typing import Any

import pytest

from hinav.bench.suite import Method, stack
from hinav.config import tune_range
from hinav.errors import InputError
from hinav.scenario.overlay import Overlay, deep_merge, parse_overlay
from hinav.tune.space import overlay, resolve

FULL = stack("improved-dwa", "adaptive-mpc")


def _names(text: str, method: Method = FULL) -> list[str]:
    return [p.name for p in resolve(text, method)]


def test_the_issue_spelling_names_the_scoring_weights_and_q() -> None:
    names = _names("planner.dwa.weights.*,controller.q")
    assert names == [
        "planner.dwa.params.goal_distance.weight",  # eq. 11's critics, in summation order
        "planner.dwa.params.velocity.weight",
        "planner.dwa.params.obstacle.weight",
        "planner.dwa.params.curvature.weight",
        "controller.state_weights[0]",
        "controller.state_weights[1]",
        "controller.state_weights[2]",
    ]
    # the standard DWA scores heading instead of goal distance and curvature
    assert _names("planner.dwa.weights", stack("dwa", "mpc")) == [
        "planner.dwa.params.heading.weight",
        "planner.dwa.params.velocity.weight",
        "planner.dwa.params.obstacle.weight",
    ]


def test_bounds_come_from_the_tuning_range_else_the_declared_constraints() -> None:
    weight, q0, np_max, ratio = resolve(
        "planner.dwa.params.obstacle.weight,controller.q[0],controller.np_max,"
        "controller.horizon_ratio",
        FULL,
    )
    assert (weight.low, weight.high, weight.log, weight.default) == (0.0, 1.0, False, 0.4)
    assert (q0.low, q0.high, q0.log, q0.default) == (0.05, 20.0, True, 0.8)
    # np_max: PosInt (gt=0) with le=MAX_HORIZON, no range of its own: [1, 50]
    assert (np_max.kind, np_max.low, np_max.high, np_max.default) == ("int", 1.0, 50.0, 20)
    assert (ratio.low, ratio.high) == (0.1, 1.0)  # its range, inside the declared [0, 1]
    # a strict bound (gt=0) is never a searched point
    (predict,) = resolve("planner.dwa.generator.max_predict_time", FULL)
    assert predict.low is not None and 0.0 < predict.low < 1e-300 and predict.high == 60.0


def test_a_range_on_the_command_line_overrides_within_the_declared_bounds() -> None:
    (k,) = resolve("controller.kappa2=0.1:2:log", FULL)
    assert (k.low, k.high, k.log) == (0.1, 2.0, True)
    with pytest.raises(InputError, match=r"declared bounds \[0, 1\]") as err:
        resolve("controller.horizon_ratio=0.5:2", FULL)
    assert str(err.value).startswith("--params: controller.horizon_ratio: ")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("planner.speed", "planner.speed: has no finite upper bound and no tuning range"),
        ("planner.dwa.generator.*", "planner.dwa.generator.step: has no finite upper bound"),
        ("planner.dwa.wieghts", "matches no tunable parameter"),
        ("controller.nonexistent", "matches no tunable parameter"),
        ("robot.max_speed", "must start with planner. or controller."),
        ("controller.kappa2=0:1:log", "bad range"),
        ("controller.kappa2=1:x", "LOW:HIGH"),
        ("planner.dwa.params.obstacle.mode=0:1", "takes no range"),
        (" , ", "name at least one parameter"),
    ],
)
def test_a_bad_parameter_is_one_line_naming_it(text: str, message: str) -> None:
    with pytest.raises(InputError) as err:
        resolve(text, FULL)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_globs_stay_in_a_segment_and_take_numbers_only() -> None:
    # obstacle's fields in order: weight, mode (a Literal), range (le=100), max (unbounded):
    # the glob skips mode, takes range, and refuses max by name
    with pytest.raises(InputError, match=r"planner\.dwa\.params\.obstacle\.max: has no"):
        resolve("planner.dwa.params.obstacle.*", FULL)
    names = _names("planner.dwa.params.obstacle.*,planner.dwa.params.obstacle.max=0.5:3")
    assert names == [f"planner.dwa.params.obstacle.{f}" for f in ("weight", "range", "max")]
    (mode,) = resolve("planner.dwa.params.obstacle.mode", FULL)  # named exactly: its values
    assert mode.kind == "choice" and mode.choices == ("arc", "clearance")
    # ** crosses segments; * does not
    assert _names("planner.dwa.params.**.weight") == _names("planner.dwa.params.*.weight")
    assert len(_names("planner.dwa.params.*.weight")) == 5  # every registered critic
    with pytest.raises(InputError, match="matches no tunable parameter"):
        resolve("planner.dwa.*.weight", FULL)  # dwa.params.obstacle.weight is 2 segments down


def test_the_method_s_own_parameters_are_the_defaults() -> None:
    method = Method(
        name="m",
        planner="improved-dwa",
        controller="adaptive-mpc",
        planner_params={"dwa": {"params": {"obstacle": {"weight": 0.25}}}},
        controller_params={"state_weights": [1.0, 2.0, 3.0]},
    )
    weight, q1 = resolve("planner.dwa.weights.obstacle,controller.q[1]", method)
    assert weight.default == 0.25 and q1.default == 2.0


def test_an_overlay_nests_like_a_scenario_section_and_writes_tuples_whole() -> None:
    params = resolve("planner.dwa.weights.obstacle,controller.q[1],controller.np_max", FULL)
    values: dict[str, Any] = {params[0].name: 0.3, params[1].name: 5.0, params[2].name: 12}
    out = overlay(params, values, FULL)
    assert out == {
        "planner": {"dwa": {"params": {"obstacle": {"weight": 0.3}}}},
        "controller": {"state_weights": [0.8, 5.0, 0.8], "np_max": 12},
    }
    merged = FULL.with_overlay(Overlay(planner=out["planner"], controller=out["controller"]))
    assert merged.controller_params == out["controller"]
    assert resolve("controller.q[1]", merged)[0].default == 5.0


def test_deep_merge_merges_mappings_and_replaces_the_rest() -> None:
    base = {"dwa": {"v_samples": 30, "params": {"obstacle_range": 1.0}}, "speed": 0.2}
    update = {"dwa": {"params": {"obstacle": {"weight": 0.1}}}, "speed": 0.3}
    assert deep_merge(base, update) == {
        "dwa": {"v_samples": 30, "params": {"obstacle_range": 1.0, "obstacle": {"weight": 0.1}}},
        "speed": 0.3,
    }
    assert base["speed"] == 0.2  # not mutated


def test_an_overlay_file_has_planner_and_controller_only() -> None:
    ov = parse_overlay({"planner": {"name": "dwa", "speed": 0.2}, "controller": None})
    assert ov.planner_name == "dwa" and dict(ov.planner) == {"speed": 0.2}
    assert not ov.controller
    with pytest.raises(InputError, match="unknown key"):
        parse_overlay({"robot": {}}, source="x.yaml")
    with pytest.raises(InputError, match="must be a mapping"):
        parse_overlay({"planner": [1]}, source="x.yaml")


def test_a_tuning_range_is_checked_where_it_is_declared() -> None:
    assert tune_range(0.1, 2.0, log=True) == {"tune": {"low": 0.1, "high": 2.0, "log": True}}
    for bad in ((1.0, 1.0, False), (0.0, 1.0, True), (2.0, 1.0, False)):
        with pytest.raises(ValueError):
            tune_range(bad[0], bad[1], log=bad[2])
    assert math.isfinite(resolve("controller.kappa1", FULL)[0].high or math.inf)
