"""Fuzzing every input path with hypothesis: only hinav's own one-line errors, never a crash.

Input paths: scenario YAML (structured mutations of a valid file, and character edits of
its text), map YAML + PGM image, the planner / controller sections, nav2 params, ROS 2
node params, and the command line. ``make test`` tries :data:`_fuzzlib.FAST_EXAMPLES`
inputs per path (``HINAV_FUZZ_EXAMPLES`` to change); the ``slow``-marked long run tries
:data:`_fuzzlib.LONG_EXAMPLES` (``HINAV_FUZZ_LONG``). The counts are printed at the end
of the session.
"""

from __future__ import annotations

import copy
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from _fuzzlib import (
    ACCEPTED,
    FAST_EXAMPLES,
    LONG_EXAMPLES,
    MAP_YAML,
    NAMES,
    NAV2,
    ROS2_PARAMS,
    SCENARIO,
    TRIED,
    VALUES,
    component_params,
    dump,
    fuzz_settings,
    map_files,
    mutate,
    nav2_file,
    no_hang,
    pgm,
    ros2_params,
    scenario_file,
    text_edits,
)
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from hinav.config import validate
from hinav.scenario.spec import ScenarioSpec, build_scenario

# ============================================================================ scenario YAML


def scenario_structured(data: st.DataObject) -> None:
    doc = mutate(SCENARIO, data)
    with tempfile.TemporaryDirectory() as d:
        scenario_file(dump(doc), Path(d))


def scenario_text(data: st.DataObject) -> None:
    text = text_edits(dump(SCENARIO), data)
    with tempfile.TemporaryDirectory() as d:
        scenario_file(text, Path(d), run=False)


# ============================================================================ maps

_IMAGES = ["map.pgm", "map.png", "map.bmp", "missing.pgm", "", "map"]


def map_case(data: st.DataObject) -> None:
    doc = mutate(MAP_YAML, data, max_edits=2)
    kind = data.draw(
        st.sampled_from(["valid", "valid", "pgm", "ascii", "random", "png-bytes"]), label="image"
    )
    w = data.draw(st.integers(-2, 40), label="w")
    h = data.draw(st.integers(-2, 40), label="h")
    maxval = data.draw(st.sampled_from([0, 1, 100, 255, 256, 65535, 65536, -1]), label="max")
    if kind == "valid":
        fill = data.draw(st.sampled_from([0, 100, 205, 254, 255]), label="fill")
        image = pgm(max(w, 1), max(h, 1), 255 if maxval <= 0 else min(maxval, 65535), fill)
    elif kind == "pgm":
        image = pgm(max(w, 0), max(h, 0), max(maxval, 1) if maxval != 0 else 255)
        cut = data.draw(st.integers(0, len(image)), label="cut")
        if data.draw(st.booleans(), label="truncate"):
            image = image[:cut]
        image = image.replace(b"%d %d" % (max(w, 0), max(h, 0)), b"%d %d" % (w, h), 1)
        image = image.replace(b"\n%d\n" % max(maxval, 1), b"\n%d\n" % maxval, 1)
    elif kind == "ascii":
        vals = data.draw(st.lists(st.integers(-5, 70000), max_size=50), label="vals")
        image = f"P2\n{w} {h}\n{maxval}\n".encode() + " ".join(map(str, vals)).encode()
    elif kind == "png-bytes":
        image = b"\x89PNG\r\n\x1a\n" + data.draw(st.binary(max_size=200), label="png")
    else:
        image = data.draw(st.binary(max_size=300), label="bytes")
    name = data.draw(st.sampled_from(_IMAGES), label="name")
    if isinstance(doc, dict) and doc.get("image") == "map.pgm" and name:
        doc["image"] = name
    with tempfile.TemporaryDirectory() as d:
        map_files(doc, image, name or "map.pgm", Path(d))


# ============================================================================ parameters

_BASE: list[Any] = []


def _base_scenario() -> Any:
    """The fuzz scenario with its path blocked at once (the planner replans in the first
    cycles, with the parameters under test) and 0.6 s long."""
    if not _BASE:
        doc = copy.deepcopy(SCENARIO)
        doc["world"]["obstacles"].append({"circle": {"center": [0.8, 0.0], "radius": 0.2}})
        doc["sim"]["max_time"] = 0.6
        doc["faults"] = {"lidar": {"noise_std": 0.01}, "mpc": {"failure_rate": 0.2}}
        _BASE.append(build_scenario(validate(ScenarioSpec, doc)))
    return _BASE[0]


_PLANNER_PARAMS: dict[str, Any] = {
    "lookahead": 2.0,
    "subgoal": "adaptive",
    "dwa": {"v_samples": 5, "w_samples": 7, "predict_time": 1.0, "critics": "improved"},
    "tracking": {"horizon": 1.0},
    "speed": 0.2,
}
_CONTROLLER_PARAMS: dict[str, Any] = {
    "backend": "osqp",
    "horizon": 6,
    "state_weights": [0.8, 0.8, 0.8],
    "deadline_ms": 50.0,
    "inject_failure_rate": 0.1,
}


def _name(data: st.DataObject, valid: list[str], label: str) -> str:
    name = data.draw(st.sampled_from([*valid, "<other>"]), label=label)
    return data.draw(NAMES, label=label) if name == "<other>" else name


def _numeric_fields() -> list[tuple[str, str, tuple[str, ...]]]:
    """``(planner, controller, path)`` of every number of the components' config models."""
    from hinav.control.dwa_direct import DWADirectConfig
    from hinav.control.mpc.tracker import AdaptiveMPCConfig, StandardMPCConfig
    from hinav.control.pid import PIDConfig
    from hinav.planning.config import PlannerConfig
    from hinav.planning.critics.base import CriticParams
    from hinav.planning.dwa import DWAConfig, GeneratorConfig
    from hinav.planning.subgoal import AdaptiveSubgoalConfig, FixedSubgoalConfig
    from hinav.planning.tracking import TrackingConfig

    sections: list[tuple[str, str, tuple[str, ...], Any]] = [
        ("improved-dwa", "mpc", (), PlannerConfig),
        ("improved-dwa", "mpc", ("dwa",), DWAConfig),
        ("improved-dwa", "mpc", ("dwa", "generator"), GeneratorConfig),
        ("improved-dwa", "mpc", ("dwa", "params"), CriticParams),
        ("improved-dwa", "mpc", ("tracking",), TrackingConfig),
        ("improved-dwa", "mpc", ("subgoal_params",), AdaptiveSubgoalConfig),
        ("dwa", "mpc", ("subgoal_params",), FixedSubgoalConfig),
        ("improved-dwa", "mpc", ("controller",), StandardMPCConfig),
        ("improved-dwa", "adaptive-mpc", ("controller",), AdaptiveMPCConfig),
        ("improved-dwa", "pid", ("controller",), PIDConfig),
        ("none", "dwa-direct", ("controller",), DWADirectConfig),
    ]
    out = []
    for planner, controller, prefix, model in sections:
        for name, f in model.model_fields.items():
            text = str(f.annotation)
            if ("float" in text or "int" in text) and not any(
                t in text for t in ("dict", "tuple", "Literal", "list")
            ):
                out.append((planner, controller, (*prefix, name)))
    return out


_FIELDS: list[tuple[str, str, tuple[str, ...]]] = []
_EXTREMES = [1e9, 1e-9, 1e6, 1e4, 10**9, 10**6, 0, -1.0, 1e-300]


def params_case(data: st.DataObject) -> None:
    if data.draw(st.integers(0, 2), label="extreme") == 0:  # one number at an extreme
        if not _FIELDS:
            _FIELDS.extend(_numeric_fields())
        planner, controller, path = data.draw(st.sampled_from(_FIELDS), label="field")
        value = data.draw(st.sampled_from(_EXTREMES), label="value")
        pp: dict[str, Any] = {}
        cp: dict[str, Any] = {"backend": "osqp"} if "mpc" in controller else {}
        target, keys = (cp, path[1:]) if path[0] == "controller" else (pp, path)
        for k in keys[:-1]:
            target = target.setdefault(k, {})
        target[keys[-1]] = value
        component_params(planner, controller, pp, cp, _base_scenario())
        return
    planner = _name(data, ["improved-dwa", "improved-dwa", "dwa", "none"], "planner")
    controller = _name(data, ["mpc", "mpc", "mpc", "pid", "dwa-direct"], "controller")
    if controller == "adaptive-mpc" and data.draw(st.booleans(), label="slow"):
        controller = "mpc"  # keep the expensive solver build rare
    pp = mutate(_PLANNER_PARAMS if planner != "none" else {"speed": 0.2}, data, max_edits=3)
    cp = mutate(_CONTROLLER_PARAMS if "mpc" in controller else {}, data, max_edits=3)
    component_params(planner, controller, pp, cp, _base_scenario())


# ============================================================================ nav2 / ros2


def nav2_case(data: st.DataObject) -> None:
    doc = mutate(NAV2, data)
    with tempfile.TemporaryDirectory() as d:
        scn = Path(d) / "scenario.yaml"
        scn.write_text(dump(SCENARIO), encoding="utf-8")
        nav2_file(doc, scn, Path(d))


def ros2_case(data: st.DataObject) -> None:
    doc = mutate(ROS2_PARAMS, data)
    with tempfile.TemporaryDirectory() as d:
        ros2_params(doc, Path(d))


# ============================================================================ command line

_RUNNER = CliRunner()
_INT_TEXT = st.one_of(
    st.integers(-5, 5).map(str),
    st.sampled_from(["0", "-1", "1e3", "nan", "inf", "", "2**40", "9" * 30, "x", "1.5"]),
)
_OPTIONS = {
    "run": [
        ("--planner", NAMES | st.text(max_size=8)),
        ("--controller", NAMES | st.text(max_size=8)),
        ("--seed", _INT_TEXT),
        ("--fps", _INT_TEXT),
        ("--nav2-params", st.sampled_from(["NAV2", "MISSING", "DIR", "SCEN"])),
        ("--quiet", None),
        ("--trace", None),
    ],
    "bench": [
        ("--trials", _INT_TEXT),
        ("--episodes", _INT_TEXT),
        ("--jobs", _INT_TEXT),
        ("--seed", _INT_TEXT),
        ("--keep-logs", _INT_TEXT),
        ("--worlds", st.sampled_from(["0:3", "1,2", "maze", "", "x:y", "0:0:0", "[", "-1"])),
        ("--resume", None),
        ("--no-report", None),
        ("--scheduler", st.sampled_from(["", "tcp://", "nonsense"])),
    ],
    "perf": [("--only", st.text(max_size=10) | st.sampled_from(["dwa", "mpc,x", ""]))],
}
_SUITES = st.sampled_from(["smoke", "soak", "all", "barn[0:2]", "mrpb[x]", "smoke[1]", "nope"])


def _file(kind: str, d: Path) -> str:
    return {
        "SCEN": str(d / "scenario.yaml"),
        "MAP": str(d / "map.yaml"),
        "NAV2": str(d / "nav2.yaml"),
        "DIR": str(d),
        "MISSING": str(d / "missing.yaml"),
        "GARBAGE": str(d / "garbage.yaml"),
    }.get(kind, kind)


def cli_case(data: st.DataObject, monkeypatch: pytest.MonkeyPatch) -> None:
    import hinav.bench.perf as perf
    import hinav.bench.runner as runner

    monkeypatch.setattr(runner, "_sweep", lambda *a, **k: None)  # no trials are run
    monkeypatch.setattr(perf, "run_perf", lambda *a, **k: [])
    command = data.draw(
        st.sampled_from(["run", "validate", "bench", "report", "export", "perf", "list", "?"]),
        label="command",
    )
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        docs = {"SCEN": SCENARIO, "MAP": MAP_YAML, "NAV2": NAV2}
        for kind, doc in docs.items():
            edited = mutate(doc, data, max_edits=2) if command == "validate" else doc
            Path(_file(kind, d)).write_text(dump(edited), encoding="utf-8")
        (d / "map.pgm").write_bytes(pgm(10, 10))
        Path(_file("GARBAGE", d)).write_bytes(data.draw(st.binary(max_size=64), label="g"))
        (d / "log.npz").write_bytes(data.draw(st.binary(max_size=64), label="npz"))
        args: list[str]
        if command == "validate":
            kind = data.draw(st.sampled_from(["SCEN", "MAP", "NAV2", "DIR", "MISSING", "GARBAGE"]))
            args = ["validate", _file(kind, d)]
        elif command in ("run", "bench", "perf"):
            if command == "run":
                args = ["run", _file("SCEN", d), "--out", str(d / "out"), "--no-plot"]
            elif command == "bench":
                args = ["bench", data.draw(_SUITES, label="suite"), "--out", str(d / "b")]
                args.append("--no-progress")
            else:
                args = ["perf"]
            for name, values in _OPTIONS[command]:
                if data.draw(st.booleans(), label=f"use {name}"):
                    args.append(name)
                    if values is not None:
                        args.append(_file(data.draw(values, label=name), d))
        elif command == "report":
            where = st.sampled_from([str(d), str(d / "nope"), _file("SCEN", d)])
            args = ["report", data.draw(where, label="dir")]
        elif command == "export":
            args = ["export", data.draw(st.sampled_from([str(d), str(d / "x")])), "--bag"]
            args.append(str(d / "out.mcap"))
        elif command == "list":
            args = ["list"]
        else:
            args = data.draw(st.lists(st.text(max_size=8) | NAMES, max_size=4), label="argv")
            if args and args[0] in ("ros2", "run", "bench", "perf", "export"):
                args = args[1:]  # these start nodes, run episodes or time things
        TRIED["command line"] += 1
        with no_hang():
            result = _RUNNER.invoke(
                __import__("hinav.cli", fromlist=["app"]).app, args, catch_exceptions=True
            )
    if result.exit_code in (0, 1):
        ACCEPTED["command line"] += 1
    exc = result.exception
    assert exc is None or isinstance(exc, SystemExit), (args, repr(exc))
    assert result.exit_code in (0, 1, 2), (args, result.exit_code, result.output)
    assert "Traceback" not in result.output, (args, result.output)
    err = result.stderr if hasattr(result, "stderr") else ""
    lines = [line for line in err.splitlines() if line.startswith("hinav: error:")]
    if result.exit_code == 2 and lines:
        assert len(lines) == 1, (args, err)


# ============================================================================ the tests

CASES: dict[str, Callable[..., None]] = {
    "scenario-structured": scenario_structured,
    "scenario-text": scenario_text,
    "map": map_case,
    "params": params_case,
    "nav2": nav2_case,
    "ros2": ros2_case,
}


def _fuzzer(case: Callable[[st.DataObject], None], examples: int) -> Callable[[], None]:
    @fuzz_settings(examples)
    @given(data=st.data())
    def fuzz(data: st.DataObject) -> None:
        case(data)

    def run() -> None:
        before = sum(TRIED.values())
        fuzz()
        # the examples reached the code under test (not all discarded before it)
        assert sum(TRIED.values()) - before >= examples // 2

    return run


@pytest.mark.parametrize("name", sorted(CASES))
def test_fuzz(name: str) -> None:
    _fuzzer(CASES[name], FAST_EXAMPLES)()


@fuzz_settings(FAST_EXAMPLES)
@given(data=st.data())
def test_fuzz_command_line(data: st.DataObject, monkeypatch: pytest.MonkeyPatch) -> None:
    cli_case(data, monkeypatch)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_fuzz_long(name: str) -> None:
    _fuzzer(CASES[name], LONG_EXAMPLES)()


@pytest.mark.slow
@fuzz_settings(LONG_EXAMPLES)
@given(data=st.data())
def test_fuzz_command_line_long(data: st.DataObject, monkeypatch: pytest.MonkeyPatch) -> None:
    cli_case(data, monkeypatch)


def test_seed_documents_are_valid(tmp_path: Path) -> None:
    """The fuzzers start from valid inputs (else they would only test the first check)."""
    assert scenario_file(dump(SCENARIO), tmp_path) == "ok"
    assert map_files(MAP_YAML, pgm(10, 10), "map.pgm", tmp_path) == "ok"
    scn = tmp_path / "s.yaml"
    scn.write_text(dump(SCENARIO))
    assert nav2_file(NAV2, scn, tmp_path) == "ok"
    assert ros2_params(ROS2_PARAMS, tmp_path) == "ok"
    base = _base_scenario()
    assert (
        component_params("improved-dwa", "mpc", _PLANNER_PARAMS, _CONTROLLER_PARAMS, base) == "ok"
    )


def test_hang_guard_fires() -> None:
    from _fuzzlib import Hang

    with pytest.raises(Hang), no_hang(0.2):
        while True:
            np.sqrt(2.0)


_ = VALUES
