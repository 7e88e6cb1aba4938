"""Fuzz tests: a memory cap for the session, and how many inputs each path was tried with."""

from __future__ import annotations

import resource
from collections.abc import Iterator
from typing import Any

import pytest
from _fuzzlib import ACCEPTED, SESSION_MEMORY_MB, TRIED, cap_address_space


@pytest.fixture(scope="session", autouse=True)
def _memory_cap() -> Iterator[None]:
    """Cap the address space while fuzzing (a runaway allocation fails with MemoryError
    instead of exhausting a shared machine)."""
    limits = cap_address_space(SESSION_MEMORY_MB)
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, limits)


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Under pytest-xdist a worker hands its counts to the controlling process, which
    prints their sum (``tests/conftest.py``)."""
    workeroutput = getattr(session.config, "workeroutput", None)
    if workeroutput is not None:
        workeroutput["fuzz_tried"] = dict(TRIED)
        workeroutput["fuzz_accepted"] = dict(ACCEPTED)


def pytest_terminal_summary(terminalreporter: Any) -> None:
    if not TRIED:
        return
    terminalreporter.section("fuzzed inputs per input path")
    for path, n in sorted(TRIED.items()):
        terminalreporter.write_line(f"{path}: {n} ({ACCEPTED[path]} accepted)")
    terminalreporter.write_line(f"total: {sum(TRIED.values())}")
