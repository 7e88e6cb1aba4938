"""The result of one MPC solve, and the held-input convention of the control horizon.

(Re-exported by :mod:`hinav.control.mpc.problem`, where they were first defined.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hinav._types import FloatArray
from hinav.interfaces.control import SolveStatus


@dataclass(frozen=True)
class Solution:
    """The result of one MPC solve.

    Attributes:
        status: What happened; only :attr:`SolveStatus.SUCCESS` solutions are applied.
        u: ``(Nc, 2)`` optimal inputs (v [m/s], omega [rad/s]); the solver's last iterate
            (or the initial guess) when the solve failed.
        states: ``(Np + 1, 3)`` predicted poses under ``u`` held beyond Nc; row 0 is the
            initial state. Yaw is continuous (unwrapped), not wrapped.
        cost: The objective (eq. 19) of ``u`` [-]; ``nan`` when not finite.
        iterations: Solver iterations (SQP / interior-point / ADMM).
        solve_ms: Wall-clock time of the whole solve call [ms].
        message: The solver's own return status, for the log.
    """

    status: SolveStatus
    u: FloatArray
    states: FloatArray
    cost: float
    iterations: int
    solve_ms: float
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status.ok

    @property
    def np(self) -> int:
        """Prediction horizon Np."""
        return int(self.states.shape[0] - 1)

    @property
    def nc(self) -> int:
        """Control horizon Nc."""
        return int(self.u.shape[0])

    def inputs(self) -> FloatArray:
        """``(Np, 2)`` the input sequence over the prediction horizon (held beyond Nc)."""
        return hold_inputs(self.u, self.np)


def hold_inputs(u: FloatArray, horizon: int) -> FloatArray:
    """Extend ``(Nc, 2)`` inputs to ``(horizon, 2)`` by holding the last one.

    Args:
        u: ``(Nc, 2)`` inputs, ``Nc >= 1``.
        horizon: Number of rows wanted (may be less than Nc: the first rows are kept).

    Returns:
        ``(horizon, 2)`` inputs.
    """
    u = np.asarray(u, dtype=float).reshape(-1, 2)
    index = np.minimum(np.arange(horizon), len(u) - 1)
    return np.asarray(u[index])


__all__ = ["Solution", "hold_inputs"]
