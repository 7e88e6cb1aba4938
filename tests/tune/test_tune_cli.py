"""``hinav tune`` on the command line: one-line errors, the missing extra, its outputs, and
``best.yaml`` taken by ``hinav run --params`` and ``hinav bench --params``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

HINAV = [sys.executable, "-m", "hinav.cli"]
TOY = ["tune", "tune-toy", "--params", "planner.dwa.weights.obstacle,controller.horizon_ratio"]
SCENE = """
name: tune-small
robot: {radius: 0.15, max_speed: 0.3}
start: [0.0, 0.0, 0.0]
goal: [1.5, 0.0]
global_path: {points: [[0, 0], [1.5, 0]]}
world: {bounds: [-1, -1.5, 2.5, 1.5]}
sim: {max_time: 20.0}
"""


def hinav(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*HINAV, *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    ("params", "needle"),
    [
        ("planner.speed", "--params: planner.speed: has no finite upper bound"),
        ("planner.dwa.weights.nonesuch", "planner.dwa.weights.nonesuch: no scoring critic"),
        ("controller.horizon_ratio=0.5:3", "leaves the field's declared bounds"),
        ("controller.bogus", "controller.bogus: matches no tunable parameter"),
    ],
)
def test_bad_params_exit_2_with_one_line(tmp_path: Path, params: str, needle: str) -> None:
    r = hinav("tune", "tune-toy", "--params", params, "--out", str(tmp_path / "o"))
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hinav: error: ") and needle in lines[0]
    assert not (tmp_path / "o" / "study.sqlite").exists()


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--objective", "barn-score"], "needs a suite that records barn_score"),
        (["--objective", "speed"], "unknown objective 'speed'"),
        (["--sampler", "cmaes", "--objective", "time,success"], "cmaes optimises one objective"),
        (["--method", "nope"], "no method 'nope' in tune-toy"),
        (["--held-back-worlds", "0"], "--held-back-worlds"),
    ],
)
def test_bad_options_exit_2(tmp_path: Path, extra: list[str], needle: str) -> None:
    r = hinav(*TOY, "--out", str(tmp_path / "o"), *extra)
    assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_a_missing_extra_names_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib.util

    from typer.testing import CliRunner

    from hinav.cli import app

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "optuna" else real(name, *a)
    )
    res = CliRunner().invoke(app, [*TOY, "--out", "unused"])
    assert res.exit_code == 2
    assert "needs the 'tune' extra: pip install 'hinav[tune]'" in res.output


def test_importing_hinav_does_not_import_optuna() -> None:
    code = "import sys, hinav, hinav.cli, hinav.tune.commands; print('optuna' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "False"


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tune") / "study"
    r = hinav(*TOY, "--trials", "8", "--jobs", "1", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "held-back worlds" in r.stdout and "best: trial" in r.stdout
    return out


def test_the_study_writes_its_files_and_resume_adds_nothing(study: Path) -> None:
    for name in ("study.sqlite", "results.sqlite", "tune.json", "best.yaml", "result.json",
                 "report.md", "figures/history.png", "figures/importances.png"):  # fmt: skip
        assert (study / name).is_file(), name
    result = json.loads((study / "result.json").read_text())
    assert len(result["trials"]) == 8 and result["held_back"]["best_trial"] == result["recommended"]
    r = hinav(*TOY, "--trials", "8", "--jobs", "1", "--out", str(study), "--no-progress")
    assert r.returncode == 2 and "pass --resume" in r.stderr
    r = hinav(*TOY, "--trials", "8", "--jobs", "1", "--out", str(study), "--resume",
              "--no-progress")  # fmt: skip
    assert r.returncode == 0 and "0 trials asked and 0 told now, 0 episodes run" in r.stdout


def test_hinav_report_leaves_a_study_s_report_alone(study: Path) -> None:
    before = (study / "report.md").read_text()
    r = hinav("report", str(study))
    assert r.returncode == 2 and "holds a hinav tune study" in r.stderr
    assert (study / "report.md").read_text() == before


def test_best_yaml_runs_in_hinav_run(study: Path, tmp_path: Path) -> None:
    scn = tmp_path / "s.yaml"
    scn.write_text(SCENE)
    r = hinav("run", str(scn), "--params", str(study / "best.yaml"), "--out", str(tmp_path / "o"),
              "--no-plot", "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    meta = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert meta["status"] == "succeeded"
    # the overlay reaches the stack: a value its model refuses is named
    bad = yaml.safe_load((study / "best.yaml").read_text())
    bad["controller"]["horizon_ratio"] = 2.0
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(bad))
    r = hinav("run", str(scn), "--params", str(tmp_path / "bad.yaml"), "--out",
              str(tmp_path / "o2"), "--no-plot", "--quiet")  # fmt: skip
    assert r.returncode == 2 and "controller.horizon_ratio" in r.stderr
    r = hinav("run", str(scn), "--params", str(study / "best.yaml"), "--planner", "dwa", "--out",
              str(tmp_path / "o3"), "--no-plot", "--quiet")  # fmt: skip
    assert (
        r.returncode == 2
        and "best.yaml: planner.name: is for planner 'improved-dwa', not 'dwa'" in r.stderr
    )


def test_best_yaml_is_merged_into_a_bench_sweep(study: Path, tmp_path: Path) -> None:
    from hinav.bench.store import read_store

    out = tmp_path / "bench"
    r = hinav("bench", "tune-toy", "--params", str(study / "best.yaml"), "--trials", "2",
              "--jobs", "1", "--out", str(out), "--no-progress", "--no-report")  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert "merged into tune-toy/improved-dwa+adaptive-mpc" in r.stdout
    best = yaml.safe_load((study / "best.yaml").read_text())
    with read_store(out) as store:
        (config,) = {json.dumps(rec.config, sort_keys=True) for rec in store.records()}
    stored = json.loads(config)
    assert stored["controller_params"]["horizon_ratio"] == best["controller"]["horizon_ratio"]
    r = hinav("bench", "smoke", "--params", str(study / "best.yaml"), "--out", str(tmp_path / "s"))
    assert r.returncode == 2 and "no method of smoke uses its components" in r.stderr
