"""Regression tests of the crashes the fuzzers found: each input is now a one-line
validation error naming its field (before: a traceback, a hang or an exhausted memory)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
from _fuzzlib import NAV2, SCENARIO, dump, nav2_file, scenario_file
from typer.testing import CliRunner

from hinav.cli import app
from hinav.config import validate
from hinav.errors import InputError
from hinav.io.yamlio import parse_yaml
from hinav.scenario.spec import ScenarioSpec, build_scenario
from hinav.scenario.stack import build_navigator
from hinav.sim.episode import run_episode


def edited(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    doc = copy.deepcopy(SCENARIO)
    target = doc
    for p in path[:-1]:
        target = target[p]
    target[path[-1]] = value
    return doc


SCENARIO_CRASHES = [
    # (where, value, the field the error names) — what it did before the fix
    (("seed",), -1, "seed"),  # ValueError from numpy's SeedSequence
    (("sim", "control_period"), 6.4e68, "sim.control_period"),  # OSQPException
    (("sim", "control_period"), 6.7e15, "sim.control_period"),  # 1e17 physics steps: a hang
    (("sim", "dt"), 1e-6, "sim"),  # 1e5 physics steps per period: a hang
    (("global_path", "points"), [[0.0, 0.0], [4.0, -2.4e9]], "global_path.points"),  # 361 GiB
    (("global_path", "spacing"), 1e-9, "global_path.spacing"),  # 4e9 path points
    (("world", "obstacles", 3, "moving", "waypoints", 0, 0), 1.3e154, "world.obstacles"),
    (("robot", "max_speed"), 1.2e77, "robot"),  # overflow in the MPC set-up
    (("robot", "max_accel"), 2.225073858507e-311, "robot"),  # NaN rollout grid in safety
    (("robot", "max_yaw_accel"), 1e-300, "robot"),
    (("sensor", "lidar", "beams"), 90_000_000, "sensor.lidar.beams"),  # MemoryError
    (("sensor", "lidar", "range"), 1e6, "sensor.lidar.range"),
    (("controller", "horizon"), 6_000_000, "controller"),  # casadi Map::init failure
    (("controller", "horizon"), 200, "controller"),  # a 33 s solver build: a hang
    (("controller", "state_weights"), [-0.8, 0.8, 0.8], "controller"),  # ValueError
    (("planner", "dwa"), {"predict_time": 1e6}, "planner.dwa"),  # 1 PiB clearance grid
    (("planner", "dwa"), {"rollout_step": 1e-9}, "planner.dwa"),  # 22 GiB of rollouts
    (("planner", "dwa"), {"field_resolution": 1e-9}, "planner.dwa"),
    (("planner", "dwa"), {"margin": 1e6}, "planner.dwa"),
    (("planner", "dwa"), {"generator": {"v_samples": 10**9}}, "planner.dwa"),
    (("planner", "dwa"), {"params": {"obstacle_range": 1e6}}, "planner.dwa"),
    (("planner", "join_length"), 1e9, "planner.join_length"),  # 74 GiB
    (("planner", "via_offsets"), 1e9, "planner.via_offsets"),  # 74 GiB
    (("planner", "tracking"), {"horizon": 1e9}, "planner.tracking"),  # std::bad_alloc
    (("planner", "subgoal_params"), {"spacing": 1e-9}, "planner.subgoal_params"),
]


@pytest.mark.parametrize(("path", "value", "field"), SCENARIO_CRASHES)
def test_fuzzed_scenario_crashes_are_validation_errors(
    path: tuple[Any, ...], value: Any, field: str, tmp_path: Path
) -> None:
    doc = edited(path, value)
    scn_file = tmp_path / "s.yaml"
    scn_file.write_text(dump(doc))
    with pytest.raises(InputError) as info:
        from hinav.scenario.spec import load_scenario

        scn = load_scenario(scn_file)
        build_navigator(scn)
        run_episode(scn)
    msg = str(info.value)
    assert "\n" not in msg and field in msg, msg
    assert scenario_file(dump(doc), tmp_path) == "refused"


def test_a_robot_that_barely_brakes_gets_a_coarser_stopping_rollout(tmp_path: Path) -> None:
    """max_accel 5e-10 m/s^2 asked the safety layer for a 1e9-sample rollout (MemoryError);
    now the sample step grows instead, down to the smallest limit hinav accepts (below it,
    a denormal limit made the stopping time infinite: refused, see SCENARIO_CRASHES)."""
    assert scenario_file(dump(edited(("robot", "max_accel"), 1e-3)), tmp_path) == "ok"


def test_a_key_with_a_newline_is_named_on_one_line() -> None:
    doc = edited(("planner",), {"name": "improved-dwa", "\n": None})
    with pytest.raises(InputError) as info:
        build_navigator(build_scenario(validate(ScenarioSpec, doc)))
    assert "\n" not in str(info.value) and "planner.'\\n': unknown key" in str(info.value)


def test_a_control_character_in_yaml_is_one_line() -> None:
    with pytest.raises(InputError) as info:
        parse_yaml("\x1fname: x\n", source="s.yaml")
    assert "\n" not in str(info.value) and "unacceptable character" in str(info.value)


def test_nav2_critics_holding_a_list_are_no_crash(tmp_path: Path) -> None:
    doc = copy.deepcopy(NAV2)
    doc["controller_server"]["ros__parameters"]["FollowPath"]["critics"] = [[], "GoalDist"]
    scn = tmp_path / "s.yaml"
    scn.write_text(dump(SCENARIO))
    assert nav2_file(doc, scn, tmp_path) == "ok"


def test_negative_seed_on_the_command_line_is_exit_2(tmp_path: Path) -> None:
    scn = tmp_path / "s.yaml"
    scn.write_text(dump(SCENARIO))
    result = CliRunner().invoke(app, ["run", str(scn), "--seed", "-1", "--out", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert "--seed" in result.stderr and "greater than or equal to 0" in result.stderr


def test_two_identical_appearing_obstacles(tmp_path: Path) -> None:
    """Comparing injected obstacles by value compared numpy arrays (a ValueError)."""
    doc = copy.deepcopy(SCENARIO)
    doc["faults"]["obstacles"] = [{"time": 0.1, "distance": 0.3}] * 2
    assert scenario_file(dump(doc), tmp_path) == "ok"


@pytest.mark.parametrize(
    ("option", "value"), [("--trials", "9" * 30), ("--episodes", "2000000"), ("--jobs", "100000")]
)
def test_absurd_bench_sizes_are_exit_2(option: str, value: str, tmp_path: Path) -> None:
    """``--trials 999...9`` planned 1e30 trials (a hang)."""
    result = CliRunner().invoke(app, ["bench", "smoke", option, value, "--out", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert f"{option if option != '--episodes' else '--trials'}: must be at most" in result.stderr
