"""The sweep runner and its store: end to end, determinism, resume after SIGKILL, errors, dask."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from hinav.bench.commands import bench, report
from hinav.bench.report import build_report
from hinav.bench.runner import run_suite
from hinav.bench.store import STORE_NAME, open_store, read_store
from hinav.bench.suites import SUITES, Method, SmokeWorld, Suite, trial_seed
from hinav.errors import InputError
from hinav.sim.metrics import METRIC_KEYS, wall_clock

DRIVER = Path(__file__).with_name("_driver.py")
SMOKE = SUITES.get("smoke")
KILL_TRIALS = 8  # x 2 methods = 16 trials of ~0.3 s: long enough to be killed mid-sweep
SEED = 3


def _rows(out: Path) -> list[tuple[Any, ...]]:
    with read_store(out) as store:
        return store.deterministic_rows()


def _app() -> Any:
    import typer

    app = typer.Typer(add_completion=False)
    app.command("bench")(bench)
    app.command("report")(report)
    return app


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An uninterrupted in-process sweep of the smoke suite (the comparison baseline)."""
    out = tmp_path_factory.mktemp("reference")
    result = run_suite(
        SMOKE, trials=KILL_TRIALS, jobs=1, seed=SEED, out_dir=out, progress=False, keep_logs=1
    )
    assert result.complete and result.ran == 2 * KILL_TRIALS
    return out


def test_smoke_suite_end_to_end_into_sqlite_and_report(reference: Path) -> None:
    db = sqlite3.connect(reference / STORE_NAME)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    cols = [r[1] for r in db.execute("PRAGMA table_info(trials)")]
    for c in (
        "suite",
        "method",
        "trial",
        "seed",
        "config_hash",
        "status",
        "metrics",
        "timings",
        "wall_s",
        "started_at",
        "finished_at",
    ):
        assert c in cols
    rows = db.execute(
        "SELECT suite, method, trial, seed, trial_seed, status, metrics, timings "
        "FROM trials ORDER BY method, trial"
    ).fetchall()
    assert len(rows) == 2 * KILL_TRIALS
    assert {r[1] for r in rows} == {"none+pid", "none+pid-slow"}
    for suite, _, trial, seed, tseed, status, metrics, timings in rows:
        assert suite == "smoke" and seed == SEED and tseed == trial_seed(SEED, trial)
        assert status == "succeeded"
        m, t = json.loads(metrics), json.loads(timings)
        assert {k for k in METRIC_KEYS if not wall_clock(k)} <= set(m)
        assert not any("_ms" in k for k in m)  # wall-clock numbers live in timings
        assert t["wall_s"] > 0 and t["control_ms_mean"] > 0
        assert 5.5 < m["path_length_m"] < 6.5
    # the slow method is slower: the planner parameters reached the stack
    times = {
        meth: [json.loads(r[6])["time_s"] for r in rows if r[1] == meth]
        for meth in ("none+pid", "none+pid-slow")
    }
    assert min(times["none+pid-slow"]) > max(times["none+pid"])
    # logs of the first keep_logs=1 trial of each method, enough to redraw the world
    with read_store(reference) as store:
        assert store.log_keys("smoke") == [("none+pid", 0), ("none+pid-slow", 0)]
        log = store.log("smoke", "none+pid", 0)
        assert log is not None
        assert len(log.columns["x"]) == len(log.timing["control_ms"]) > 100
        assert log.global_path.shape[1] == 2
        assert log.scenario == SMOKE.spec(0, SEED)
    summary, path = build_report(reference)
    on_disk = json.loads((reference / "summary.json").read_text())
    assert on_disk["suites"].keys() == summary["suites"].keys() == {"smoke"}
    method = on_disk["suites"]["smoke"]["methods"]["none+pid"]
    for key in (
        "trials",
        "completed",
        "status_counts",
        "success_rate",
        "metrics",
        "metrics_successful",
        "timings",
    ):
        assert key in method
    assert method["trials"] == KILL_TRIALS
    assert method["success_rate"]["value"] == 1.0
    stat = method["metrics"]["path_length_m"]
    assert stat["n"] == KILL_TRIALS and stat["ci95"][0] <= stat["mean"] <= stat["ci95"][1]
    text = path.read_text()
    assert "## smoke" in text
    assert "| method | trials | statuses | success (95 % CI) |" in text
    assert "| none+pid-slow | 8 | succeeded 8 | 100 % (8/8)" in text
    assert (reference / "figures" / "paths_smoke.png").stat().st_size > 10_000


def test_same_seed_gives_identical_rows_and_another_seed_does_not(
    reference: Path, tmp_path: Path
) -> None:
    again = run_suite(SMOKE, trials=2, jobs=2, seed=SEED, out_dir=tmp_path / "a", progress=False)
    assert again.complete
    ref = [r for r in _rows(reference) if r[2] < 2]
    assert _rows(tmp_path / "a") == ref  # in parallel, in another order: the same rows
    other = run_suite(
        SMOKE, trials=2, jobs=1, seed=SEED + 1, out_dir=tmp_path / "b", progress=False
    )
    assert other.complete
    assert _rows(tmp_path / "b") != ref


def test_existing_directory_is_refused_without_resume(reference: Path) -> None:
    with pytest.raises(InputError, match="pass --resume"):
        run_suite(SMOKE, trials=1, out_dir=reference, progress=False)
    result = CliRunner().invoke(
        _app(), ["bench", "smoke", "--out", str(reference), "--no-progress"]
    )
    assert result.exit_code == 2
    assert "already holds results" in result.output and "--resume" in result.output
    resumed = CliRunner().invoke(
        _app(),
        [
            "bench",
            "smoke",
            "--out",
            str(reference),
            "--resume",
            "--trials",
            str(KILL_TRIALS),
            "--seed",
            str(SEED),
            "--no-progress",
            "--no-report",
        ],
    )
    assert resumed.exit_code == 0, resumed.output
    assert "0 trials run, 16 already stored" in resumed.output
    with pytest.raises(InputError, match="seed"):
        run_suite(SMOKE, trials=1, seed=SEED + 5, out_dir=reference, resume=True, progress=False)


def test_cli_rejects_unknown_suite_listing_the_known_ones(tmp_path: Path) -> None:
    result = CliRunner().invoke(_app(), ["bench", "nope", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "unknown suite 'nope'" in result.output and "smoke" in result.output
    result = CliRunner().invoke(_app(), ["report", str(tmp_path / "missing")])
    assert result.exit_code == 2


def test_resume_runs_only_the_missing_trials(tmp_path: Path) -> None:
    first = run_suite(SMOKE, trials=1, jobs=1, seed=SEED, out_dir=tmp_path, progress=False)
    assert (first.ran, first.skipped) == (2, 0)
    with open_store(tmp_path) as store:
        before = {r.key: r.finished_at for r in store.records()}
    second = run_suite(
        SMOKE, trials=2, jobs=1, seed=SEED, out_dir=tmp_path, resume=True, progress=False
    )
    assert (second.planned, second.skipped, second.ran) == (4, 2, 2)
    with open_store(tmp_path) as store:
        after = {r.key: r.finished_at for r in store.records()}
    assert before and all(after[k] == v for k, v in before.items())  # nothing repeated
    assert len(after) == 4


def test_a_trial_that_raises_is_recorded_as_error_and_the_sweep_goes_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    suite = Suite(
        name="test-errors",
        description="a good method, a bad parameter and a missing component",
        default_trials=2,
        methods=(
            Method(name="good", planner="none", controller="pid"),
            Method(
                name="bad-param",
                planner="none",
                controller="pid",
                controller_params={"no_such_gain": 1.0},
            ),
            Method(name="missing", planner="none", controller="no-such-controller"),
        ),
        generator=SmokeWorld(),
    )
    result = run_suite(suite, jobs=1, out_dir=tmp_path / "direct", progress=False)
    assert (result.ran, result.errors) == (6, 4)
    assert not result.complete
    assert any("no-such-controller" in w for w in result.warnings)
    with read_store(tmp_path / "direct") as store:
        recs = {(r.method, r.trial): r for r in store.records()}
    assert recs[("good", 0)].status == recs[("good", 1)].status == "succeeded"
    bad = recs[("bad-param", 0)]
    assert bad.status == "error" and bad.metrics == {}
    assert bad.error is not None and "no_such_gain" in bad.error and "\n" not in bad.error
    missing = recs[("missing", 1)]
    assert missing.status == "error" and missing.error is not None
    assert missing.error.startswith("unknown controller 'no-such-controller' (known: ")
    # resume retries error rows (a harness failure is not a result) but not the others
    again = run_suite(suite, jobs=1, out_dir=tmp_path / "direct", resume=True, progress=False)
    assert (again.skipped, again.ran) == (2, 4)
    # through the CLI: exit 1 when trials could not run, and the report still builds
    monkeypatch.setitem(SUITES._items, suite.name, suite)
    res = CliRunner().invoke(
        _app(),
        [
            "bench",
            "test-errors",
            "--out",
            str(tmp_path / "cli"),
            "--jobs",
            "1",
            "--no-progress",
            "--trials",
            "1",
        ],
    )
    assert res.exit_code == 1, res.output
    text = (tmp_path / "cli" / "report.md").read_text()
    assert "raised (status `error`" in text and "no_such_gain" in text


def test_invalid_arguments_are_input_errors(tmp_path: Path) -> None:
    for kwargs in ({"trials": 0}, {"jobs": 0}, {"seed": -1}, {"keep_logs": -1}):
        with pytest.raises(InputError):
            run_suite(SMOKE, out_dir=tmp_path, progress=False, **kwargs)  # type: ignore[arg-type]
    assert not (tmp_path / STORE_NAME).exists()


def _count(db_path: Path) -> int:
    try:
        db = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True, timeout=5)
        try:
            return int(db.execute("SELECT COUNT(*) FROM trials").fetchone()[0])
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def test_sweep_killed_by_sigkill_resumes_to_the_uninterrupted_results(
    reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        str(DRIVER),
        "bench",
        "smoke",
        "--trials",
        str(KILL_TRIALS),
        "--jobs",
        "2",
        "--seed",
        str(SEED),
        "--out",
        str(out),
        "--no-progress",
        "--no-report",
        "--keep-logs",
        "1",
    ]
    proc = subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 90
        while _count(out / STORE_NAME) < 3:
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the sweep wrote no rows"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:  # pragma: no cover - only when an assertion fired
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    n_before = _count(out / STORE_NAME)
    assert 3 <= n_before < 2 * KILL_TRIALS  # really killed mid-sweep
    with read_store(out) as store:
        before = {r.key: r.finished_at for r in store.records()}
    resumed = run_suite(
        SMOKE,
        trials=KILL_TRIALS,
        jobs=2,
        seed=SEED,
        out_dir=out,
        resume=True,
        progress=False,
        keep_logs=1,
    )
    assert resumed.complete
    assert (resumed.skipped, resumed.ran) == (n_before, 2 * KILL_TRIALS - n_before)
    assert _rows(out) == _rows(reference)
    with read_store(out) as store:
        after = {r.key: r.finished_at for r in store.records()}
        assert store.log_keys("smoke") == [("none+pid", 0), ("none+pid-slow", 0)]
    assert before and all(after[k] == v for k, v in before.items())


def test_dask_cluster_gives_the_same_rows(reference: Path, tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        result = run_suite(
            SMOKE,
            trials=2,
            seed=SEED,
            out_dir=tmp_path,
            scheduler=cluster.scheduler_address,
            progress=False,
            keep_logs=1,
        )
    assert result.complete and result.ran == 4
    assert _rows(tmp_path) == [r for r in _rows(reference) if r[2] < 2]
    with read_store(tmp_path) as store:
        workers = {r.worker for r in store.records()}
        log = store.log("smoke", "none+pid", 0)
    assert workers and all(":" in w for w in workers)
    assert log is not None and np.all(np.isfinite(log.columns["x"]))


def test_a_file_that_is_not_a_store_is_an_input_error(tmp_path: Path) -> None:
    (tmp_path / STORE_NAME).write_bytes(b"not a database, just some bytes " * 64)
    with pytest.raises(InputError, match="not a hinav results store"):
        read_store(tmp_path)
    with pytest.raises(InputError, match="run `hinav bench` first"):
        read_store(tmp_path / "elsewhere")
