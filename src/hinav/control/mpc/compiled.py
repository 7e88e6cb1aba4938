"""Which implementation runs the MPC tracker's per-cycle loops: compiled kernels or numpy.

The compiled kernels (:mod:`hinav.control.mpc.kernels`, numba) are the default when numba
is installed; the numpy code beside each call site is the reference and the fallback.
Both give the same floats (the tests compare them). The kernels module, and numba with
it, is imported on the first call that needs it, not with ``hinav``; the first call on a
machine also compiles the kernels (then cached on disk).

Set ``HINAV_COMPILED=0`` in the environment (as for the DWA's kernels,
:mod:`hinav.planning.backend`), or call :func:`use_compiled` (``False``), to run the
numpy code.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType

_state: dict[str, bool] = {"enabled": os.environ.get("HINAV_COMPILED", "1") != "0"}
_loaded: list[ModuleType | None] = []


def kernels() -> ModuleType | None:
    """The compiled kernels module, or ``None`` (switched off, or numba is missing)."""
    if not _state["enabled"]:
        return None
    if not _loaded:
        module: ModuleType | None
        try:
            from hinav.control.mpc import kernels as module
        except ImportError:  # numba is an ordinary dependency; tolerate an install without
            module = None
        _loaded.append(module)
    return _loaded[0]


def set_compiled(enabled: bool) -> bool:
    """Switch the compiled kernels on or off; returns the previous setting."""
    previous = _state["enabled"]
    _state["enabled"] = bool(enabled)
    return previous


@contextmanager
def use_compiled(enabled: bool) -> Iterator[None]:
    """Run a block with the compiled kernels switched on or off."""
    previous = set_compiled(enabled)
    try:
        yield
    finally:
        set_compiled(previous)


__all__ = ["kernels", "set_compiled", "use_compiled"]
