"""A study killed by SIGKILL mid-run and resumed ends with the trials (and so the best
trial) of an uninterrupted study of the same seed, whatever the number of workers."""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("optuna")

STUDY = [
    "tune", "tune-toy", "--params", "planner.dwa.weights.obstacle,controller.horizon_ratio",
    "--trials", "16", "--batch", "4", "--seed", "3", "--no-progress", "--no-held-back",
    "--no-figures",
]  # fmt: skip


def _hinav(out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "hinav.cli", *STUDY, "--out", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _told(out: Path) -> int:
    path = out / "study.sqlite"
    if not path.is_file():  # connecting would create it, and the study would refuse it
        return 0
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1.0) as db:
            row = db.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()
            return int(row[0])
    except sqlite3.Error:
        return 0


def _trials(out: Path) -> list[tuple[Any, ...]]:
    import optuna

    study = optuna.load_study(study_name="hinav-tune", storage=f"sqlite:///{out / 'study.sqlite'}")
    return [(t.number, t.state.name, t.params, t.values) for t in study.trials]


def test_a_killed_study_resumes_to_the_uninterrupted_one(tmp_path: Path) -> None:
    ref = _hinav(tmp_path / "ref", "--jobs", "1")
    assert ref.wait(timeout=300) == 0, ref.stdout.read() if ref.stdout else ""
    reference = _trials(tmp_path / "ref")
    assert len(reference) == 16

    out = tmp_path / "killed"
    proc = _hinav(out, "--jobs", "2")
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None and _told(out) < 6:
        time.sleep(0.02)
    assert proc.poll() is None, "the study ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    assert proc.wait(timeout=60) == -signal.SIGKILL
    told = _told(out)
    assert 6 <= told < 16

    resumed = _hinav(out, "--jobs", "2", "--resume")
    assert resumed.wait(timeout=300) == 0, resumed.stdout.read() if resumed.stdout else ""
    text = resumed.stdout.read() if resumed.stdout else ""
    assert f"best: trial {_best(reference)}" in text
    assert _trials(out) == reference


def _best(trials: list[tuple[Any, ...]]) -> int:
    done = [t for t in trials if t[1] == "COMPLETE"]
    return int(min(done, key=lambda t: (t[3][0], t[0]))[0])
