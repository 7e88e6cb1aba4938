"""Fuzz the results store: damaged ``results.sqlite`` files given to ``hinav report`` and
``--resume`` are hinav's one-line error (exit 2) or read as they are, never a crash.

A real store of a small sweep is the seed; each example overwrites bytes, zeroes pages,
truncates or appends garbage, then reports from it (``hinav report DIR --no-figures``) and
opens it for resuming.
"""

from __future__ import annotations

import functools
import tempfile
from pathlib import Path

import pytest
from _fuzzlib import FAST_EXAMPLES, LONG_EXAMPLES, Crash, attempt, fuzz_settings
from hypothesis import given
from hypothesis import strategies as st

PAGE = 4096


@functools.cache
def seed_store() -> bytes:
    """The bytes of the store of a one-trial smoke sweep (built once per process)."""
    from hinav.bench.runner import run_suite

    out = Path(tempfile.mkdtemp(prefix="hinav-fuzz-store-"))
    run_suite("smoke", trials=1, jobs=1, out_dir=out, progress=False, keep_logs=1)
    return (out / "results.sqlite").read_bytes()


def damaged(data: st.DataObject) -> bytes:
    raw = bytearray(seed_store())
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        kind = data.draw(st.sampled_from(["bytes", "page", "truncate", "append"]), label="kind")
        if kind == "bytes" and raw:
            at = data.draw(st.integers(0, len(raw) - 1), label="at")
            new = data.draw(st.binary(min_size=1, max_size=64), label="new")
            raw[at : at + len(new)] = new
        elif kind == "page" and len(raw) > PAGE:
            page = data.draw(st.integers(0, len(raw) // PAGE - 1), label="page")
            raw[page * PAGE : (page + 1) * PAGE] = bytes(PAGE)
        elif kind == "truncate":
            raw = raw[: data.draw(st.integers(0, len(raw)), label="length")]
        else:
            raw += data.draw(st.binary(min_size=1, max_size=PAGE), label="garbage")
    return bytes(raw)


def store_case(data: st.DataObject) -> None:
    from hinav.bench.report import build_report
    from hinav.bench.store import open_store

    with tempfile.TemporaryDirectory(prefix="hinav-fuzz-") as tmp:
        d = Path(tmp)
        (d / "results.sqlite").write_bytes(damaged(data))

        def body() -> None:
            build_report(d, figures=False)
            with open_store(d) as store:  # what --resume opens
                store.count()
                store.suites()

        try:
            attempt("results store", body)
        except Crash as crash:
            pytest.fail(str(crash), pytrace=False)


def test_seed_store_reports() -> None:
    from hinav.bench.report import build_report

    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "results.sqlite").write_bytes(seed_store())
        summary, _ = build_report(Path(tmp), figures=False)
        assert list(summary["suites"]) == ["smoke"]


@fuzz_settings(FAST_EXAMPLES)
@given(data=st.data())
def test_fuzz_results_store(data: st.DataObject) -> None:
    store_case(data)


@pytest.mark.slow
@fuzz_settings(LONG_EXAMPLES)
@given(data=st.data())
def test_fuzz_results_store_long(data: st.DataObject) -> None:
    store_case(data)
