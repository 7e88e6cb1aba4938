"""A store is refused, in one line, when it is not the sweep being resumed or not hinav's;
a resumed sweep of several suites may hold rows of only some of them."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from hinav.bench.runner import _same_sweep, run_suite
from hinav.bench.store import Store
from hinav.bench.suites import resolve_suites
from hinav.errors import InputError


@pytest.fixture(scope="module")
def smoke_store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("smoke")
    run_suite("smoke", trials=1, jobs=1, out_dir=out, progress=False, keep_logs=0)
    return out / "results.sqlite"


def test_a_sweep_of_several_suites_resumes_with_rows_of_only_one(
    smoke_store: Path, tmp_path: Path
) -> None:
    store_file = tmp_path / "results.sqlite"
    store_file.write_bytes(smoke_store.read_bytes())
    smoke, scene1 = resolve_suites("smoke")[0], resolve_suites("scene-1")[0]
    with Store(store_file) as store:
        _same_sweep(store, [smoke, scene1], tmp_path)  # scene-1 has no finished trial yet
        with pytest.raises(InputError, match="holds the sweep of smoke, not of scene-1"):
            _same_sweep(store, [scene1], tmp_path)


def test_a_store_of_another_layout_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    path = tmp_path / "results.sqlite"
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        db.execute("INSERT INTO meta VALUES ('schema_version', '1')")
        db.execute("CREATE TABLE trials (suite TEXT, method TEXT, trial INTEGER)")
    with pytest.raises(InputError, match="table trials has the columns suite, method, trial"):
        Store(path)


@pytest.mark.parametrize("version", ["abc", "2"])
def test_another_schema_version_is_refused(smoke_store: Path, tmp_path: Path, version: str) -> None:
    path = tmp_path / "results.sqlite"
    path.write_bytes(smoke_store.read_bytes())
    with sqlite3.connect(path) as db:
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (version,))
    with pytest.raises(InputError, match=f"store schema version '{version}'"):
        Store(path)


def test_a_refused_store_leaves_no_connection_open(tmp_path: Path) -> None:
    import os

    path = tmp_path / "results.sqlite"
    path.write_bytes(b"not a database" * 100)
    before = len(os.listdir("/proc/self/fd"))
    errors = []
    for _ in range(20):
        try:
            Store(path)
        except InputError as exc:
            errors.append(exc)
    assert len(errors) == 20
    assert len(os.listdir("/proc/self/fd")) <= before + 1
