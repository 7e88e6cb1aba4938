"""Every user mistake is exit 2 with one line naming the file or option and the field.

One table: the command line, what the files hold, the expected exit code and the words of
the one line. Run in-process through :func:`hinav.cli.main`, as the console script runs it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from hinav.cli import main

HERE = Path(__file__).parent
SCENE = """
name: small
robot: {radius: 0.15, max_speed: 0.3}
start: [0.0, 0.0, 0.0]
goal: [2.0, 0.0]
global_path: {points: [[0, 0], [2, 0]]}
world: {bounds: [-1, -1, 3, 1]}
sim: {max_time: 20.0}
"""
MAP = "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"


def _files(tmp: Path) -> None:
    (tmp / "s.yaml").write_text(SCENE)
    (tmp / "afile").write_text("x")
    (tmp / "m.pgm").write_bytes(b"P5\n2 2\n255\n" + bytes([255, 255, 0, 255]))
    (tmp / "ros2.yaml").write_text("hinav:\n  ros__parameters:\n    scenario: s.yaml\n")


def _write(name: str, text: str) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        (tmp / name).write_text(text)

    return setup


def _bytes(name: str, data: bytes) -> Callable[[Path], None]:
    def setup(tmp: Path) -> None:
        (tmp / name).write_bytes(data)

    return setup


def _nothing(tmp: Path) -> None:
    return None


def _smoke_sweep(out: Path) -> None:
    """A stored one-trial smoke sweep in ``out`` (overwritten by a damaging setup)."""
    from hinav.bench.runner import run_suite

    run_suite("smoke", trials=1, jobs=1, out_dir=out, progress=False, keep_logs=0)


# (id, setup, argv, exit code, words the one line must hold)
CASES: list[tuple[str, Callable[[Path], None], list[str], int, list[str]]] = [
    ("out is a file", _nothing, ["run", "s.yaml", "--out", "afile"], 2, ["--out", "is a file"]),
    ("out under a file", _nothing, ["run", "s.yaml", "--out", "afile/x"], 2, ["--out"]),
    ("out is the scenario", _nothing, ["run", "s.yaml", "--out", "s.yaml"], 2, ["--out"]),
    ("bag is a directory", _nothing, ["run", "s.yaml", "--bag", "."], 2, ["--bag", "directory"]),
    ("bag under a file", _nothing, ["run", "s.yaml", "--bag", "afile/b.mcap"], 2, ["--bag"]),
    ("huge seed", _nothing, ["run", "s.yaml", "--seed", str(2**70)], 2, ["--seed"]),
    ("negative seed", _nothing, ["run", "s.yaml", "--seed", "-1"], 2, ["--seed"]),
    ("seed not a number", _nothing, ["run", "s.yaml", "--seed", "x"], 2, ["--seed"]),
    ("unknown option", _nothing, ["run", "--nope"], 2, ["--nope"]),
    ("unknown planner", _nothing, ["run", "s.yaml", "--planner", "foo"], 2, ["--planner", "foo"]),
    ("unknown controller", _nothing, ["run", "s.yaml", "--controller", "MPC"], 2, ["--controller"]),
    (
        "sub-goal rule for no planner",
        _nothing,
        ["run", "s.yaml", "--planner", "none", "--subgoal", "fixed"],
        2,
        ["--subgoal", "takes no sub-goal rule"],
    ),
    (
        "ros2 params missing scenario",
        _write("r.yaml", "hinav:\n  ros__parameters:\n    scenario: nosuch.yaml\n"),
        ["validate", "r.yaml"],
        2,
        ["r.yaml", "scenario", "nosuch.yaml", "file not found"],
    ),
    ("unknown command", _nothing, ["nope"], 2, ["nope"]),
    (
        "name with a path",
        _write("n.yaml", SCENE.replace("name: small", "name: ../../x")),
        ["validate", "n.yaml"],
        2,
        ["n.yaml", "name", "one path component"],
    ),
    (
        "absolute name",
        _write("n.yaml", SCENE.replace("name: small", "name: /abs/x")),
        ["run", "n.yaml"],
        2,
        ["n.yaml", "name"],
    ),
    (
        "duplicate key",
        _write("d.yaml", SCENE + "goal: [3.0, 0.0]\n"),
        ["validate", "d.yaml"],
        2,
        ["d.yaml", "line 9", "duplicate key 'goal'"],
    ),
    (
        "huge speed",
        _write("v.yaml", SCENE.replace("max_speed: 0.3", "max_speed: 1e308")),
        ["validate", "v.yaml"],
        2,
        ["v.yaml", "robot.max_speed", "[m/s]", "1e+308"],
    ),
    (
        "map resolution absurd",
        _write("map.yaml", MAP.replace("0.05", "1.0e-300")),
        ["validate", "map.yaml"],
        2,
        ["map.yaml", "resolution", "[m/cell]"],
    ),
    (
        "map too big",
        _bytes("big.pgm", b"P5\n20000 20000\n255\n" + bytes(64)),
        ["validate", "big.yaml"],
        2,
        ["big.pgm", "image", "cells"],
    ),
    (
        "map image a text file",
        _write("t.yaml", "image: s.yaml\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"),
        ["validate", "t.yaml"],
        2,
        ["s.yaml", "image"],
    ),
    (
        "ros2 params bad topic",
        _write("r.yaml", "hinav:\n  ros__parameters:\n    topics: {odom: 'bad topic'}\n"),
        ["validate", "r.yaml"],
        2,
        ["r.yaml", "hinav.topics.odom", "topic name"],
    ),
    (
        "ros2 params bad rate",
        _write("r.yaml", "hinav:\n  ros__parameters:\n    control_rate: -10.0\n"),
        ["validate", "r.yaml"],
        2,
        ["r.yaml", "hinav.control_rate"],
    ),
    (
        "ros2 params unknown key",
        _write("r.yaml", "hinav:\n  ros__parameters:\n    control_rat: 10.0\n"),
        ["validate", "r.yaml"],
        2,
        ["r.yaml", "hinav.control_rat", "unknown key"],
    ),
    (
        "ros2 params missing map",
        _write("r.yaml", "hinav:\n  ros__parameters:\n    map: nowhere.yaml\n"),
        ["validate", "r.yaml"],
        2,
        ["nowhere.yaml", "cannot read"],
    ),
    ("validate a built-in name", _nothing, ["validate", "aisle"], 0, []),
    ("validate ros2 params", _nothing, ["validate", "ros2.yaml"], 0, []),
    ("validate an unknown name", _nothing, ["validate", "nope"], 2, ["nope", "built-in"]),
    ("bench out is a file", _nothing, ["bench", "smoke", "--out", "afile"], 2, ["--out"]),
    ("bench out under a file", _nothing, ["bench", "smoke", "--out", "afile/x"], 2, ["--out"]),
    ("bench huge seed", _nothing, ["bench", "smoke", "--seed", str(2**70)], 2, ["--seed"]),
    (
        "bench resume of another suite",
        _nothing,
        ["bench", "scene-1", "--resume", "--out", "sweep", "--no-progress"],
        2,
        ["sweep", "holds the sweep of smoke"],
    ),
    (
        "report a damaged store",
        _bytes("sweep/results.sqlite", b"SQLite format 3\x00" + bytes(range(256)) * 16),
        ["report", "sweep"],
        2,
        ["results.sqlite"],
    ),
    (
        "resume a damaged store",
        _bytes("sweep/results.sqlite", b"not a database at all" * 50),
        ["bench", "smoke", "--resume", "--out", "sweep", "--no-progress"],
        2,
        ["results.sqlite", "not a hinav results store"],
    ),
    (
        "export a corrupt trace",
        _nothing,
        ["export", "run", "--bag", "b.mcap"],
        2,
        ["trace.json", "not a trace"],
    ),
]


@pytest.mark.parametrize(
    ("setup", "argv", "code", "words"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_user_mistakes_are_exit_2_in_one_line(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    setup: Callable[[Path], None],
    argv: list[str],
    code: int,
    words: list[str],
) -> None:
    _files(tmp_path)
    (tmp_path / "big.yaml").write_text(MAP.replace("m.pgm", "big.pgm"))
    (tmp_path / "sweep").mkdir()
    if "sweep" in argv:
        _smoke_sweep(tmp_path / "sweep")
    setup(tmp_path)
    if argv[0] == "export":
        pytest.importorskip("rosbags")
        monkeypatch.chdir(tmp_path)
        monkeypatch.setattr(sys, "argv", ["hinav", "run", "s.yaml", "--out", "run", "--quiet"])
        with pytest.raises(SystemExit):
            main()
        (tmp_path / "run" / "trace.json").write_text('[{"t": 0.0}')
        capsys.readouterr()
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["hinav", *argv])
    with pytest.raises(SystemExit) as exit_:
        main()
    err = capsys.readouterr().err
    assert exit_.value.code == code, err
    assert "Traceback" not in err and "internal error" not in err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert lines[0].startswith("hinav: error: ")
        for word in words:
            assert word in lines[0], (word, lines[0])


def test_a_second_run_leaves_no_output_of_the_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _files(tmp_path)
    (tmp_path / "mine.txt").write_text("a user's file")
    monkeypatch.chdir(tmp_path)
    for extra in (["--trace"], []):
        monkeypatch.setattr(
            sys, "argv", ["hinav", "run", "s.yaml", "--out", ".", "--quiet", *extra]
        )
        with pytest.raises(SystemExit) as exit_:
            main()
        assert exit_.value.code == 0
    assert not (tmp_path / "trace.json").exists()  # the first run's trace is gone
    assert (tmp_path / "metrics.json").exists() and (tmp_path / "mine.txt").exists()


def test_edge_cases_found_by_review(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A damaged log.npz, a shared ROS 2 launch params file, a private topic without '/'."""
    from hinav.errors import InputError
    from hinav.ros2.config import Ros2NodeConfig, load_node_config

    _files(tmp_path)
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "log.npz").write_bytes(b"PK\x03\x04garbage")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["hinav", "export", "run", "--bag", "b.mcap"])
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 2
    shared = "map_server:\n  ros__parameters:\n    yaml_filename: m.yaml\n"
    (tmp_path / "shared.yaml").write_text(shared + "hinav:\n  ros__parameters:\n    x: 1\n")
    with pytest.raises(InputError, match=r"hinav\.x: unknown key"):
        load_node_config(tmp_path / "shared.yaml")  # hinav's node is read, not the first
    with pytest.raises(ValueError, match="topic name"):
        Ros2NodeConfig.model_validate({"topics": {"odom": "~odom"}})
