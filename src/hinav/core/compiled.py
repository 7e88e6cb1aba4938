"""Whether the compiled (numba) kernels run, and the core layer's kernels module.

One switch for the whole library: :mod:`hinav.planning.backend` reads and sets the same
state. The kernels (:mod:`hinav.core.kernels`) are imported, and numba with them, on the
first call that needs them, not with ``hinav``; the first call on a machine also
compiles them (then cached on disk). Set ``HINAV_COMPILED=0`` in the environment, or
switch off through :func:`hinav.planning.backend.use_compiled`, to run the numpy code,
which stays the reference: the tests compare the two.
"""

from __future__ import annotations

import os
from types import ModuleType

STATE: dict[str, bool] = {"enabled": os.environ.get("HINAV_COMPILED", "1") != "0"}
"""``{"enabled": bool}``, shared with :mod:`hinav.planning.backend`."""

_loaded: list[ModuleType | None] = []


def core_kernels() -> ModuleType | None:
    """:mod:`hinav.core.kernels`, or ``None`` (switched off, or numba is missing)."""
    if not STATE["enabled"]:
        return None
    if not _loaded:
        module: ModuleType | None
        try:
            from hinav.core import kernels as module
        except ImportError:  # numba is an ordinary dependency; tolerate an install without
            module = None
        _loaded.append(module)
    return _loaded[0]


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


__all__ = ["STATE", "core_kernels", "warm_up_core"]
