"""A sweep killed by SIGTERM or SIGKILL leaves no worker behind, and --resume finishes it
with the rows of an uninterrupted sweep (real subprocesses)."""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hinav.bench.store import read_store

pytestmark = [
    pytest.mark.loop,
    pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc"),
]

SWEEP = ["bench", "smoke", "--trials", "8", "--jobs", "2", "--no-progress", "--no-report"]


def _hinav(out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "hinav.cli", *SWEEP, "--out", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _children(pid: int) -> set[int]:
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            continue
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended


def _stored(out: Path) -> int:
    try:
        with sqlite3.connect(out / "results.sqlite", timeout=1.0) as db:
            return int(db.execute("SELECT COUNT(*) FROM trials").fetchone()[0])
    except sqlite3.Error:
        return 0


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[tuple[object, ...]]:
    out = tmp_path_factory.mktemp("reference")
    proc = _hinav(out)
    assert proc.wait(timeout=600) == 0, proc.stdout.read() if proc.stdout else ""
    with read_store(out) as store:
        return store.deterministic_rows()


@pytest.mark.parametrize(
    "sig",
    [
        pytest.param(signal.SIGTERM, id="SIGTERM"),
        # the SIGKILL resume is also test_bench_runner.py::test_sweep_killed_by_sigkill_...
        pytest.param(signal.SIGKILL, id="SIGKILL", marks=pytest.mark.slow),
    ],
)
def test_killed_sweep_leaves_no_worker_and_resumes_to_the_same_rows(
    tmp_path: Path, reference: list[tuple[object, ...]], sig: signal.Signals
) -> None:
    out = tmp_path / "sweep"
    proc = _hinav(out)
    workers: set[int] = set()
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        workers |= _children(proc.pid)
        if _stored(out) >= 2 and len(workers) >= 2:
            break
        time.sleep(0.1)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    workers |= _children(proc.pid)
    proc.send_signal(sig)
    code = proc.wait(timeout=60)
    assert code == (143 if sig == signal.SIGTERM else -signal.SIGKILL)
    time.sleep(5.0)
    assert [w for w in workers if _alive(w)] == []
    done = _stored(out)
    assert 0 < done < len(reference)
    resumed = _hinav(out, "--resume")
    assert resumed.wait(timeout=600) == 0, resumed.stdout.read() if resumed.stdout else ""
    with read_store(out) as store:
        assert store.deterministic_rows() == reference
