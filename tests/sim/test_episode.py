"""Closed-loop episodes: each stack on a small scene, determinism, metrics contract."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hinav.scenario.spec import ScenarioSpec, build_scenario, builtin_scenarios, load_scenario
from hinav.scenario.stack import chosen_names
from hinav.sim.episode import run_episode
from hinav.sim.log import EpisodeLog
from hinav.sim.metrics import METRIC_KEYS


def small_scene(noise: float = 0.0) -> ScenarioSpec:
    return ScenarioSpec.model_validate(
        {
            "name": "small",
            "robot": {"radius": 0.15, "max_speed": 0.3},
            "start": [0.0, 0.0, 0.0],
            "goal": [6.0, 0.0],
            "global_path": {"points": [[0.0, 0.0], [6.0, 0.0]]},
            "world": {
                "bounds": [-1.0, -2.0, 7.0, 2.0],
                "obstacles": [{"circle": {"center": [3.0, 0.05], "radius": 0.2}}],
            },
            "sensor": {"lidar": {"noise_std": noise}},
            "sim": {"max_time": 60.0},
        }
    )


@pytest.mark.parametrize(
    ("planner", "controller"),
    [
        ("improved-dwa", "adaptive-mpc"),
        ("improved-dwa", "mpc"),
        ("dwa", "adaptive-mpc"),
        ("none", "dwa-direct"),
    ],
)
def test_stacks_pass_a_single_obstacle(planner: str, controller: str) -> None:
    result = run_episode(build_scenario(small_scene()), planner=planner, controller=controller)
    assert result.status == "succeeded", result.metrics
    assert result.metrics["min_clearance_m"] > 0.0
    # the obstacle was avoided: the robot left the straight line on the way
    assert np.max(np.abs(result.log["y"])) > 0.2


def test_same_seed_same_log_bit_for_bit(tmp_path: Path) -> None:
    """The first 12 s (the approach to the post and the start of the avoidance, where
    the lidar noise of another seed changes the decisions) replay bit for bit."""
    data = small_scene(noise=0.02).model_dump()
    data["sim"]["max_time"] = 12.0
    scn = build_scenario(ScenarioSpec.model_validate(data))
    a = run_episode(scn, seed=3)
    b = run_episode(scn, seed=3)
    assert a.log.columns.keys() == b.log.columns.keys()
    for name in a.log.columns:
        np.testing.assert_array_equal(a.log[name], b.log[name], err_msg=name)
    a.log.save(tmp_path / "a")
    b.log.save(tmp_path / "b")
    assert (tmp_path / "a" / "log.npz").read_bytes() == (tmp_path / "b" / "log.npz").read_bytes()
    c = run_episode(scn, seed=4)
    assert not np.array_equal(a.log["x"], c.log["x"])


def test_metrics_contract_and_log_round_trip(tmp_path: Path) -> None:
    result = run_episode(build_scenario(small_scene()))
    for key in METRIC_KEYS:
        assert key in result.metrics
    assert result.metrics["path_length_m"] == pytest.approx(6.0, rel=0.15)
    # IAE is the time integral of the logged errors
    t = result.log["t"]
    dt = np.diff(np.append(t, result.metrics["time_s"]))
    assert result.metrics["iae_y"] == pytest.approx(np.sum(np.abs(result.log["err_y"]) * dt))
    result.log.save(tmp_path)
    back = EpisodeLog.load(tmp_path / "log.npz")
    np.testing.assert_array_equal(back["x"], result.log["x"])
    assert back.meta["planner"] == result.planner
    assert "control_ms" in back.timing


def test_default_stack_is_the_papers_full_stack() -> None:
    """The bundled scenarios name no stack, so they run the default one; that each of them
    succeeds under it, with clearance, is asserted on the golden episodes' fresh replays
    (tests/goldens/test_goldens.py), which run exactly these episodes."""
    for name in builtin_scenarios():
        assert chosen_names(load_scenario(name)) == ("improved-dwa", "adaptive-mpc"), name


@pytest.mark.parametrize("start", [[6.0, 0.45, 0.0], [6.4, 0.3, 0.0]])
def test_robot_beside_or_past_the_goal_still_reaches_it(start: list[float]) -> None:
    """Beside the end of the path, or past it: the tracker alone stops at the path's end
    (stuck, 0.3-0.45 m from the goal); the layer's goal approach drives there."""
    data = small_scene().model_dump()
    data["world"]["obstacles"] = []
    data["start"] = start
    data["sim"]["progress"] = {"distance": 0.1, "time": 5.0}
    ok = run_episode(build_scenario(ScenarioSpec.model_validate(data)))
    assert ok.status == "succeeded", ok.metrics
    assert ok.metrics["time_s"] < 5.0
    data["planner"] = {"goal_approach": False}
    off = run_episode(build_scenario(ScenarioSpec.model_validate(data)))
    assert off.status == "stuck"


def test_lateral_offset_is_rejoined_within_a_few_metres() -> None:
    """0.4 m beside a straight global path: the reference leads back onto it (the MPC's
    ``rejoin_distance``, 1 m), so the offset is below 0.07 m after 2 m; with the reference
    on the path (``rejoin_distance: 0``, and no turn to the path's heading first) and the
    paper's eq. 19 cost (the default), Q's yaw term holds it above 0.25 m; the
    horizon-invariant cost's Riccati terminal cost, which knows what an offset costs
    beyond the horizon, brings it back even then."""
    data = small_scene().model_dump()
    data["world"]["obstacles"] = []
    data["start"] = [0.0, 0.4, 0.0]

    def offset_after_2m(params: dict[str, Any]) -> float:
        data["controller"] = params
        result = run_episode(build_scenario(ScenarioSpec.model_validate(data)))
        assert result.status == "succeeded"
        x, y = np.asarray(result.log["x"]), np.asarray(result.log["y"])
        return float(abs(y[np.searchsorted(x, 2.0)]))

    assert offset_after_2m({}) < 0.07
    on_path = {"rejoin_distance": 0.0, "rotate": {"enabled": False}}
    invariant = {"terminal_cost": "riccati", "input_stages": "prediction", "horizon_rule": "window"}
    assert offset_after_2m(on_path) > 0.25
    assert offset_after_2m({**on_path, **invariant}) < 0.1
