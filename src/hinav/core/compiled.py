"""Whether the compiled (numba) kernels run: one switch for the whole library, and the one
loader of every layer's kernels module.

Each layer keeps its kernels in its own module (:mod:`hinav.core.kernels`,
:mod:`hinav.planning.kernels`, :mod:`hinav.control.mpc.kernels`,
:mod:`hinav.nav.safety.kernels`) and gets it through :func:`load_kernels`, so the module,
and numba with it, is imported on the first call that needs it, not with ``hinav``; the
first call on a machine also compiles the kernels (then cached on disk). Set
``HINAV_COMPILED=0`` in the environment, or switch off with :func:`use_compiled`, to run
the numpy code, which stays the reference: the tests compare the two.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType

STATE: dict[str, bool] = {"enabled": os.environ.get("HINAV_COMPILED", "1") != "0"}
"""``{"enabled": bool}``: whether the kernels run (:func:`set_compiled`)."""

_modules: dict[str, ModuleType | None] = {}


def load_kernels(name: str) -> ModuleType | None:
    """The kernels module ``name`` (imported once), or ``None``: switched off, or numba is
    missing (it is an ordinary dependency; an install without it runs the numpy code)."""
    if not STATE["enabled"]:
        return None
    if name not in _modules:
        try:
            _modules[name] = importlib.import_module(name)
        except ImportError:
            _modules[name] = None
    return _modules[name]


def core_kernels() -> ModuleType | None:
    """:mod:`hinav.core.kernels`, or ``None`` (:func:`load_kernels`)."""
    return load_kernels("hinav.core.kernels")


def set_compiled(enabled: bool) -> bool:
    """Switch every layer's compiled kernels on or off; returns the previous setting."""
    previous = STATE["enabled"]
    STATE["enabled"] = bool(enabled)
    return previous


@contextmanager
def use_compiled(enabled: bool) -> Iterator[None]:
    """Run a block with the compiled kernels switched on or off."""
    previous = set_compiled(enabled)
    try:
        yield
    finally:
        set_compiled(previous)


def warm_up_core() -> bool:
    """Compile (or load from the disk cache) the core kernels now, on tiny inputs, so the
    first control cycle does not pay for it. Returns whether the kernels are in use."""
    kernels = core_kernels()
    if kernels is None:
        return False
    import numpy as np

    pts = np.zeros((1, 2))
    square = np.array([[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]])
    starts, ends = square, np.roll(square, -1, axis=0)
    owner = np.zeros(4, dtype=np.int64)
    kernels.nearest_points(pts, pts)
    kernels.disc_clearance(0.0, 0.0, 0.1, pts, np.ones(1), starts, ends, owner, 1)
    kernels.cast_polygons(0.0, 0.0, np.array([[1.0, 0.0]]), starts, ends, owner, 1, 5.0, np.ones(1))
    return True


__all__ = ["STATE", "core_kernels", "load_kernels", "set_compiled", "use_compiled", "warm_up_core"]
