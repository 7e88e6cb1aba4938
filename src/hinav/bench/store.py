"""The results store of a sweep: one SQLite file, one row per finished trial.

``DIR/results.sqlite`` is written by the sweep's parent process only, one transaction per
finished trial (``journal_mode=WAL``, ``synchronous=FULL``), so a sweep killed at any
moment (even by SIGKILL) leaves every trial it reported complete and nothing half
written. The report and its figures are built from this file alone.

Schema (version :data:`SCHEMA_VERSION`)::

    meta(key TEXT PRIMARY KEY, value TEXT)          -- schema_version, created_at, hinav
    trials(
        suite TEXT, method TEXT, trial INTEGER,     -- PRIMARY KEY (suite, method, trial)
        seed INTEGER,          -- base seed of the sweep
        trial_seed INTEGER,    -- the episode seed (suites.trial_seed(seed, trial))
        config_hash TEXT,      -- Suite.config_hash(method): method config + generator
                               -- (name, version, parameters) + hinav version
        config TEXT,           -- JSON of the method config
        status TEXT,           -- episode status (succeeded, collided, timeout, stuck)
                               -- or "error" (the trial raised; see error)
        error TEXT,            -- one-line error message, NULL unless status = error
        metrics TEXT,          -- JSON: the episode metrics minus wall-clock timings, plus
                               -- the suite's extra metrics (deterministic for a seed)
        timings TEXT,          -- JSON: wall_s and <column>_{mean,p95,max} [ms] of every
                               -- timing column (control_ms, solve_ms, ...)
        wall_s REAL,           -- wall time of the trial (world generation + episode) [s]
        started_at TEXT, finished_at TEXT,          -- ISO 8601 UTC, ms
        worker TEXT,           -- host:pid that ran it
        hinav_version TEXT)
    logs(
        suite TEXT, method TEXT, trial INTEGER,     -- PRIMARY KEY (suite, method, trial)
        config_hash TEXT,
        scenario TEXT,         -- JSON scenario spec of the trial's world
        npz BLOB)              -- np.savez_compressed of the per-cycle log (see encode_log)
"""

from __future__ import annotations

import functools
import io
import json
import sqlite3
import zipfile
import zlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path as FsPath
from typing import Any, TypeVar

import numpy as np

from hinav import __version__ as HINAV_VERSION
from hinav._types import FloatArray
from hinav.errors import InputError

SCHEMA_VERSION = 1
STORE_NAME = "results.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
    suite TEXT NOT NULL,
    method TEXT NOT NULL,
    trial INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    trial_seed INTEGER NOT NULL,
    config_hash TEXT NOT NULL,
    config TEXT NOT NULL,
    status TEXT NOT NULL,
    error TEXT,
    metrics TEXT NOT NULL,
    timings TEXT NOT NULL,
    wall_s REAL NOT NULL,
    started_at TEXT NOT NULL,
    finished_at TEXT NOT NULL,
    worker TEXT NOT NULL,
    hinav_version TEXT NOT NULL,
    PRIMARY KEY (suite, method, trial)
);
CREATE TABLE IF NOT EXISTS logs (
    suite TEXT NOT NULL,
    method TEXT NOT NULL,
    trial INTEGER NOT NULL,
    config_hash TEXT NOT NULL,
    scenario TEXT NOT NULL,
    npz BLOB NOT NULL,
    PRIMARY KEY (suite, method, trial)
);
"""

LOG_COLUMNS = ("suite", "method", "trial", "config_hash", "scenario", "npz")
"""The ``logs`` table's columns, in order."""

TRIAL_COLUMNS = (
    "suite",
    "method",
    "trial",
    "seed",
    "trial_seed",
    "config_hash",
    "config",
    "status",
    "error",
    "metrics",
    "timings",
    "wall_s",
    "started_at",
    "finished_at",
    "worker",
    "hinav_version",
)

DETERMINISTIC_COLUMNS = (
    "suite",
    "method",
    "trial",
    "seed",
    "trial_seed",
    "config_hash",
    "config",
    "status",
    "error",
    "metrics",
)
"""The columns that the same seed reproduces exactly (all but timings and timestamps)."""


def utc_now() -> str:
    """The current time, ISO 8601 UTC with milliseconds."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


@dataclass
class StoredLog:
    """A per-cycle log kept in the store.

    Attributes:
        columns: Log columns name -> ``(N,)``.
        timing: Wall-clock columns name -> ``(N,)`` [ms].
        legends: Coded string columns -> their strings.
        meta: The episode's log meta (scenario, planner, controller, seed, status).
        global_path: ``(P, 2)`` global path points [m].
        local_paths: ``(time [s], (M, 2) points [m])`` of every new local path.
        final_pose: ``(3,)`` pose at the end [m, m, rad].
        scenario: The scenario spec dict of the world.
    """

    columns: dict[str, FloatArray]
    timing: dict[str, FloatArray]
    legends: dict[str, list[str]]
    meta: dict[str, Any]
    global_path: FloatArray
    local_paths: list[tuple[float, FloatArray]]
    final_pose: FloatArray
    scenario: dict[str, Any] = field(default_factory=dict)


def encode_log(
    columns: dict[str, FloatArray],
    timing: dict[str, FloatArray],
    *,
    legends: dict[str, list[str]],
    meta: dict[str, Any],
    global_path: FloatArray,
    local_paths: list[tuple[float, FloatArray]],
    final_pose: FloatArray,
) -> bytes:
    """A compressed ``.npz`` blob of a log: ``col/<name>``, ``timing/<name>``,
    ``global_path``, ``final_pose``, ``local_t`` ``(L,)``, ``local_offsets`` ``(L + 1,)``
    and ``local_points`` ``(sum M, 2)``, and JSON strings ``__legends__``, ``__meta__``.
    No pickled objects."""
    arrays: dict[str, Any] = {f"col/{k}": np.asarray(v) for k, v in columns.items()}
    arrays.update({f"timing/{k}": np.asarray(v) for k, v in timing.items()})
    arrays["global_path"] = np.asarray(global_path, dtype=float)
    arrays["final_pose"] = np.asarray(final_pose, dtype=float)
    arrays["local_t"] = np.array([t for t, _ in local_paths], dtype=float)
    sizes = [len(p) for _, p in local_paths]
    arrays["local_offsets"] = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    arrays["local_points"] = (
        np.vstack([p for _, p in local_paths]) if local_paths else np.zeros((0, 2))
    )
    arrays["__legends__"] = np.array(json.dumps(legends, sort_keys=True))
    arrays["__meta__"] = np.array(json.dumps(meta, sort_keys=True, default=str))
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def decode_log(blob: bytes, scenario: dict[str, Any] | None = None) -> StoredLog:
    """The inverse of :func:`encode_log`."""
    with np.load(io.BytesIO(blob), allow_pickle=False) as data:
        files = list(data.files)
        columns = {k[4:]: np.asarray(data[k]) for k in files if k.startswith("col/")}
        timing = {k[7:]: np.asarray(data[k]) for k in files if k.startswith("timing/")}
        offsets = np.asarray(data["local_offsets"])
        points = np.asarray(data["local_points"])
        times = np.asarray(data["local_t"])
        local = [(float(times[i]), points[offsets[i] : offsets[i + 1]]) for i in range(len(times))]
        return StoredLog(
            columns=columns,
            timing=timing,
            legends=json.loads(str(data["__legends__"])),
            meta=json.loads(str(data["__meta__"])),
            global_path=np.asarray(data["global_path"]),
            local_paths=local,
            final_pose=np.asarray(data["final_pose"]),
            scenario=scenario or {},
        )


@dataclass
class TrialRecord:
    """One finished trial, as the store holds it (JSON columns decoded).

    Attributes mirror the ``trials`` table (see the module docstring); ``log_scenario`` and
    ``log_npz`` are the ``logs`` row when the trial's log is kept.
    """

    suite: str
    method: str
    trial: int
    seed: int
    trial_seed: int
    config_hash: str
    config: dict[str, Any]
    status: str
    error: str | None
    metrics: dict[str, Any]
    timings: dict[str, Any]
    wall_s: float
    started_at: str
    finished_at: str
    worker: str
    hinav_version: str = HINAV_VERSION
    log_scenario: dict[str, Any] | None = None
    log_npz: bytes | None = None

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.suite, self.method, self.trial)

    def row(self) -> tuple[Any, ...]:
        """The ``trials`` row in :data:`TRIAL_COLUMNS` order."""
        return (
            self.suite,
            self.method,
            int(self.trial),
            int(self.seed),
            int(self.trial_seed),
            self.config_hash,
            _dumps(self.config),
            self.status,
            self.error,
            _dumps(self.metrics),
            _dumps(self.timings),
            float(self.wall_s),
            self.started_at,
            self.finished_at,
            self.worker,
            self.hinav_version,
        )


def _dumps(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, allow_nan=False, default=_json_default)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


_R = TypeVar("_R")


def _reading(method: Callable[..., _R]) -> Callable[..., _R]:
    """A read of the store: a damaged file (sqlite's own error, a row whose JSON or log
    does not decode) is an :class:`InputError` naming the file, not a crash."""

    @functools.wraps(method)
    def read(self: Store, *args: Any, **kwargs: Any) -> _R:
        try:
            return method(self, *args, **kwargs)
        except (
            sqlite3.DatabaseError,
            ValueError,
            TypeError,
            KeyError,
            OSError,
            zipfile.BadZipFile,
            zlib.error,
        ) as exc:
            reason = " ".join(f"{type(exc).__name__}: {exc}".split())[:80]
            raise InputError(
                f"the results store is damaged ({reason}); start a new sweep in another --out",
                source=self.path,
            ) from None

    return read


class Store:
    """The SQLite store of one sweep directory.

    Args:
        path: The ``results.sqlite`` file (created with its tables if absent).

    Raises:
        InputError: The file is not a hinav store, or one of another schema version.
    """

    def __init__(self, path: str | FsPath) -> None:
        self.path = FsPath(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        existed = self.path.is_file() and self.path.stat().st_size > 0
        self._db = sqlite3.connect(str(self.path), timeout=30.0)
        try:
            if existed:
                self._check_integrity()
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.executescript(_SCHEMA)
            cur = self._db.execute("SELECT value FROM meta WHERE key = 'schema_version'")
            row = cur.fetchone()
            if row is None:
                with self._db:
                    self._db.executemany(
                        "INSERT INTO meta (key, value) VALUES (?, ?)",
                        [
                            ("schema_version", str(SCHEMA_VERSION)),
                            ("created_at", utc_now()),
                            ("hinav_version", HINAV_VERSION),
                        ],
                    )
            elif str(row[0]) != str(SCHEMA_VERSION):
                raise InputError(
                    f"store schema version {str(row[0])[:20]!r}, this hinav reads {SCHEMA_VERSION}",
                    source=self.path,
                )
            self._check_columns()
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
            self._db.close()
            reason = " ".join(str(exc).split())[:80]
            raise InputError(f"not a hinav results store ({reason})", source=self.path) from None
        except BaseException:
            self._db.close()  # no connection outlives a refused file
            raise

    def _check_columns(self) -> None:
        """The tables have hinav's columns (a store of another layout is refused, not
        written into and reported as a broken worker pool)."""
        for table, wanted in (("trials", TRIAL_COLUMNS), ("logs", LOG_COLUMNS)):
            have = tuple(str(r[1]) for r in self._db.execute(f"PRAGMA table_info({table})"))
            if have != tuple(wanted):
                raise InputError(
                    f"table {table} has the columns {', '.join(have)[:80]}, not hinav's",
                    source=self.path,
                )

    def _check_integrity(self) -> None:
        """Refuse a damaged file before anything resumes or reports from it."""
        self._db.text_factory = bytes  # its messages may quote damaged bytes
        try:
            rows = self._db.execute("PRAGMA quick_check").fetchall()
        finally:
            self._db.text_factory = str
        if [tuple(r) for r in rows] != [(b"ok",)]:
            text = bytes(rows[0][0]).decode("utf-8", "replace") if rows else "no answer"
            first = " ".join(text.split())[:80]
            self._db.close()
            raise InputError(
                f"the results store is damaged (sqlite: {first}); start a new sweep in "
                "another --out",
                source=self.path,
            )

    @_reading
    def methods(self, suite: str) -> dict[str, set[str]]:
        """``method -> {config_hash}`` of the stored trials of ``suite``."""
        cur = self._db.execute(
            "SELECT DISTINCT method, config_hash FROM trials WHERE suite = ?", (suite,)
        )
        out: dict[str, set[str]] = {}
        for m, h in cur.fetchall():
            out.setdefault(str(m), set()).add(str(h))
        return out

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        with self._db:
            yield self._db

    # ------------------------------------------------------------------ writing
    def write(self, record: TrialRecord) -> None:
        """Insert (or replace) one trial and its log in one committed transaction; a store
        that cannot take it (a full disk, a damaged file) is an :class:`InputError`."""
        try:
            self._write(record)
        except sqlite3.Error as exc:
            reason = " ".join(f"{type(exc).__name__}: {exc}".split())[:80]
            raise InputError(
                f"cannot store trial {record.trial} of {record.suite}/{record.method} "
                f"({reason}); the trials stored before it are kept",
                source=self.path,
            ) from None

    def _write(self, record: TrialRecord) -> None:
        placeholders = ", ".join("?" for _ in TRIAL_COLUMNS)
        with self._transaction() as db:
            db.execute(
                f"INSERT OR REPLACE INTO trials ({', '.join(TRIAL_COLUMNS)}) "
                f"VALUES ({placeholders})",
                record.row(),
            )
            if record.log_npz is not None:
                db.execute(
                    "INSERT OR REPLACE INTO logs (suite, method, trial, config_hash, scenario, "
                    "npz) VALUES (?, ?, ?, ?, ?, ?)",
                    (
                        record.suite,
                        record.method,
                        int(record.trial),
                        record.config_hash,
                        _dumps(record.log_scenario or {}),
                        sqlite3.Binary(record.log_npz),
                    ),
                )
            else:
                db.execute(
                    "DELETE FROM logs WHERE suite = ? AND method = ? AND trial = ?",
                    (record.suite, record.method, int(record.trial)),
                )

    # ------------------------------------------------------------------ reading
    @_reading
    def count(self) -> int:
        """Number of stored trials."""
        return int(self._db.execute("SELECT COUNT(*) FROM trials").fetchone()[0])

    @_reading
    def suites(self) -> list[str]:
        """Suites with stored trials, in the order of their first finished trial."""
        cur = self._db.execute(
            "SELECT suite FROM trials GROUP BY suite ORDER BY MIN(finished_at), suite"
        )
        return [str(r[0]) for r in cur.fetchall()]

    @_reading
    def seeds(self, suite: str) -> set[int]:
        """Base seeds of the stored trials of ``suite``."""
        cur = self._db.execute("SELECT DISTINCT seed FROM trials WHERE suite = ?", (suite,))
        return {int(r[0]) for r in cur.fetchall()}

    @_reading
    def done(self, suite: str) -> dict[tuple[str, int], tuple[str, str]]:
        """``(method, trial) -> (config_hash, status)`` of the stored trials of ``suite``."""
        cur = self._db.execute(
            "SELECT method, trial, config_hash, status FROM trials WHERE suite = ?", (suite,)
        )
        return {(str(m), int(t)): (str(h), str(s)) for m, t, h, s in cur.fetchall()}

    @_reading
    def records(self, suite: str | None = None, method: str | None = None) -> list[TrialRecord]:
        """Stored trials (without logs) of ``suite`` (and ``method``; default: all),
        ordered by suite, method, trial."""
        sql = f"SELECT {', '.join(TRIAL_COLUMNS)} FROM trials"
        where = [(col, v) for col, v in (("suite", suite), ("method", method)) if v is not None]
        args: tuple[Any, ...] = tuple(v for _, v in where)
        if where:
            sql += " WHERE " + " AND ".join(f"{col} = ?" for col, _ in where)
        sql += " ORDER BY suite, method, trial"
        out = []
        for row in self._db.execute(sql, args).fetchall():
            d = dict(zip(TRIAL_COLUMNS, row, strict=True))
            for k in ("config", "metrics", "timings"):
                d[k] = json.loads(d[k])
            out.append(TrialRecord(**d))
        return out

    @_reading
    def deterministic_rows(self, suite: str | None = None) -> list[tuple[Any, ...]]:
        """The :data:`DETERMINISTIC_COLUMNS` of every trial, ordered (for comparisons)."""
        sql = f"SELECT {', '.join(DETERMINISTIC_COLUMNS)} FROM trials"
        args: tuple[Any, ...] = ()
        if suite is not None:
            sql += " WHERE suite = ?"
            args = (suite,)
        return [tuple(r) for r in self._db.execute(sql + " ORDER BY suite, method, trial", args)]

    @_reading
    def log_keys(self, suite: str) -> list[tuple[str, int]]:
        """``(method, trial)`` of the kept logs of ``suite``."""
        cur = self._db.execute(
            "SELECT method, trial FROM logs WHERE suite = ? ORDER BY trial, method", (suite,)
        )
        return [(str(m), int(t)) for m, t in cur.fetchall()]

    @_reading
    def log(self, suite: str, method: str, trial: int) -> StoredLog | None:
        """The kept log of one trial, or ``None``."""
        cur = self._db.execute(
            "SELECT scenario, npz FROM logs WHERE suite = ? AND method = ? AND trial = ?",
            (suite, method, int(trial)),
        )
        row = cur.fetchone()
        if row is None:
            return None
        return decode_log(bytes(row[1]), json.loads(row[0]))


def open_store(out_dir: str | FsPath) -> Store:
    """The store of sweep directory ``out_dir`` (``out_dir/results.sqlite``)."""
    return Store(FsPath(out_dir) / STORE_NAME)


def read_store(out_dir: str | FsPath) -> Store:
    """An existing store; a directory without one is an :class:`InputError`."""
    path = FsPath(out_dir) / STORE_NAME
    if not path.is_file():
        raise InputError(f"no {STORE_NAME} here (run `hinav bench` first)", source=out_dir)
    return Store(path)


__all__ = [
    "DETERMINISTIC_COLUMNS",
    "SCHEMA_VERSION",
    "STORE_NAME",
    "Store",
    "StoredLog",
    "TrialRecord",
    "decode_log",
    "encode_log",
    "open_store",
    "read_store",
    "utc_now",
]
